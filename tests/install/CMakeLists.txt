# cmake --install + a consumer project built against the installed package.
add_test(NAME install_and_consume
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.sh ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/consumer)
set_tests_properties(install_and_consume PROPERTIES LABELS apps TIMEOUT 300)
