add_executable(core_tests
  test_hdf5_helpers.cpp
  test_random.cpp)
target_link_libraries(core_tests PRIVATE hopnav::core hopnav_test_support)
gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS core)
