add_executable(hopnav
  src/main.cpp
  src/body_context.cpp
  src/cli.cpp
  src/commands.cpp
  src/cmd_convert.cpp
  src/cmd_demo.cpp
  src/cmd_evaluate.cpp
  src/cmd_export.cpp
  src/cmd_generate.cpp
  src/cmd_gravity.cpp
  src/cmd_preprocess.cpp
  src/cmd_propagate.cpp
  src/cmd_render.cpp
  src/cmd_sample.cpp
  src/cmd_simulate.cpp
  src/cmd_train.cpp
  src/cmd_info.cpp)
target_link_libraries(hopnav PRIVATE hopnav::rl hopnav::surface_features hopnav::dynamics hopnav::viz hopnav::raycast hopnav::mesh hopnav::core hopnav_warnings CLI11::CLI11 fmt::fmt
  nlohmann_json::nlohmann_json TBB::tbb MPI::MPI_CXX)
