add_executable(surface_features_tests
  test_body.cpp
  test_body_file.cpp
  test_feature_map.cpp
  test_sphere.cpp
  test_texture_bake.cpp
  test_itokawa.cpp)
target_link_libraries(surface_features_tests PRIVATE hopnav::surface_features hopnav_test_support TBB::tbb assimp::assimp)
gtest_discover_tests(surface_features_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS surface_features)
