include(GoogleTest)

# Test helpers shared by every suite: the shape-data folder and temporary files.
add_library(hopnav_test_support INTERFACE)
target_include_directories(hopnav_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(hopnav_test_support INTERFACE
  HOPNAV_SHAPES_DIR="${HOPNAV_SHAPES_DIR}"
  HOPNAV_BINARY="$<TARGET_FILE:hopnav>")
# hopnav::core for problem_of (InputError); apps_tests links no other hopnav library.
target_link_libraries(hopnav_test_support INTERFACE GTest::gtest GTest::gtest_main hopnav_warnings hopnav::core)

add_subdirectory(core)
add_subdirectory(mesh)
add_subdirectory(raycast)
add_subdirectory(viz)
add_subdirectory(dynamics)
add_subdirectory(apps)
add_subdirectory(surface_features)
add_subdirectory(rl)
add_subdirectory(install)
if(HOPNAV_PYTHON)
  add_subdirectory(python)
endif()
