add_executable(raycast_tests test_clearance_grid.cpp test_scene.cpp)
target_link_libraries(raycast_tests PRIVATE hopnav::raycast hopnav_test_support TBB::tbb)
gtest_discover_tests(raycast_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS raycast)
