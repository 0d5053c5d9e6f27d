# The Python module `hopnav` (pybind11): the compiled part `hopnav._hopnav` and the pure-Python
# package (HopEnv, spaces) beside it in ${PROJECT_BINARY_DIR}/python/hopnav, importable from the
# build tree with PYTHONPATH=build/python; `cmake --install` copies the package into the
# interpreter's site path (HOPNAV_PYTHON_INSTALL_DIR).
pybind11_add_module(hopnav_python MODULE
  src/module.cpp
  src/bind_geometry.cpp
  src/bind_simulation.cpp)
target_link_libraries(hopnav_python PRIVATE hopnav::rl hopnav::surface_features hopnav::dynamics hopnav::mesh hopnav::core hopnav_warnings TBB::tbb)
set(hopnav_python_dir ${PROJECT_BINARY_DIR}/python/hopnav)
set_target_properties(hopnav_python PROPERTIES OUTPUT_NAME _hopnav LIBRARY_OUTPUT_DIRECTORY ${hopnav_python_dir})
target_compile_definitions(hopnav_python PRIVATE HOPNAV_VERSION_STRING="${PROJECT_VERSION}")

set(hopnav_python_sources hopnav/__init__.py hopnav/env.py hopnav/spaces.py)
foreach(f ${hopnav_python_sources})
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/${f} ${PROJECT_BINARY_DIR}/python/${f} COPYONLY)
endforeach()

# The interpreter's site path (Debian: /usr/local/lib/python3.X/dist-packages), relative to the
# install prefix when it lies under it, so that `cmake --install --prefix P` stays inside P.
execute_process(COMMAND ${Python_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_path('platlib'))"
  OUTPUT_VARIABLE hopnav_site OUTPUT_STRIP_TRAILING_WHITESPACE)
string(FIND "${hopnav_site}" "${CMAKE_INSTALL_PREFIX}/" hopnav_at)
if(hopnav_at EQUAL 0)
  file(RELATIVE_PATH hopnav_site "${CMAKE_INSTALL_PREFIX}" "${hopnav_site}")
endif()
set(HOPNAV_PYTHON_INSTALL_DIR "${hopnav_site}" CACHE PATH "Where cmake --install puts the Python package hopnav (relative: to the prefix)")
install(TARGETS hopnav_python LIBRARY DESTINATION ${HOPNAV_PYTHON_INSTALL_DIR}/hopnav)
foreach(f ${hopnav_python_sources})
  install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/${f} DESTINATION ${HOPNAV_PYTHON_INSTALL_DIR}/hopnav)
endforeach()
