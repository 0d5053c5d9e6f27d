add_library(hopnav_rl STATIC
  src/evaluate.cpp
  src/figures.cpp
  src/fqi.cpp
  src/hop_dataset.cpp
  src/onboard_table.cpp
  src/policy.cpp
  src/policy_file.cpp
  src/scenario.cpp
  src/site_rules.cpp
  src/train.cpp
  src/transitions.cpp
  src/value_maps.cpp)
add_library(hopnav::rl ALIAS hopnav_rl)
target_include_directories(hopnav_rl PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(hopnav_rl
  PUBLIC hopnav::surface_features hopnav::dynamics hopnav::raycast hopnav::mesh
  PRIVATE hopnav_warnings TBB::tbb tomlplusplus::tomlplusplus fmt::fmt)
