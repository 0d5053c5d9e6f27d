add_executable(rl_tests test_export.cpp test_hop_dataset.cpp test_fqi.cpp test_localization.cpp test_policy.cpp test_risk.cpp test_scenario.cpp test_train_evaluate.cpp)
target_link_libraries(rl_tests PRIVATE hopnav::rl hopnav_test_support TBB::tbb)
target_compile_definitions(rl_tests PRIVATE HOPNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(rl_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS rl)
