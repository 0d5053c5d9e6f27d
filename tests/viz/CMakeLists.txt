add_executable(viz_tests test_render.cpp)
target_link_libraries(viz_tests PRIVATE hopnav::viz hopnav_test_support TBB::tbb)
gtest_discover_tests(viz_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS viz)
