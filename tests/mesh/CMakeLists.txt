add_executable(mesh_tests
  test_bad_inputs.cpp
  test_generate.cpp
  test_load.cpp
  test_mass_properties.cpp
  test_point_cloud.cpp
  test_remesh.cpp
  test_robustness.cpp
  test_surface_sampling.cpp
  test_textured_export.cpp
  test_validate_repair.cpp)
target_link_libraries(mesh_tests PRIVATE hopnav::mesh hopnav_test_support assimp::assimp nlohmann_json::nlohmann_json)
gtest_discover_tests(mesh_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS mesh)
