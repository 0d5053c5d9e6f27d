add_executable(rl_tests test_hop_dataset.cpp)
target_link_libraries(rl_tests PRIVATE hopnav::rl hopnav_test_support TBB::tbb)
gtest_discover_tests(rl_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS rl)
