add_executable(bench_gravity bench_gravity.cpp)
target_link_libraries(bench_gravity PRIVATE hopnav::dynamics benchmark::benchmark TBB::tbb hopnav_warnings)
target_compile_definitions(bench_gravity PRIVATE HOPNAV_SHAPES_DIR="${HOPNAV_SHAPES_DIR}")

add_executable(bench_hop bench_hop.cpp)
target_link_libraries(bench_hop PRIVATE hopnav::dynamics hopnav::raycast benchmark::benchmark TBB::tbb hopnav_warnings)
target_compile_definitions(bench_hop PRIVATE HOPNAV_SHAPES_DIR="${HOPNAV_SHAPES_DIR}")

add_executable(bench_fqi bench_fqi.cpp)
target_link_libraries(bench_fqi PRIVATE hopnav::rl benchmark::benchmark TBB::tbb hopnav_warnings)

add_executable(bench_sample bench_sample.cpp)
target_link_libraries(bench_sample PRIVATE hopnav::rl hopnav::surface_features benchmark::benchmark TBB::tbb hopnav_warnings)

add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE hopnav::surface_features hopnav::viz hopnav::raycast benchmark::benchmark TBB::tbb hopnav_warnings)
target_compile_definitions(bench_render PRIVATE HOPNAV_SHAPES_DIR="${HOPNAV_SHAPES_DIR}")

add_executable(bench_load bench_load.cpp)
target_link_libraries(bench_load PRIVATE hopnav::mesh benchmark::benchmark hopnav_warnings)
target_compile_definitions(bench_load PRIVATE HOPNAV_SHAPES_DIR="${HOPNAV_SHAPES_DIR}")

add_executable(bench_features bench_features.cpp)
target_link_libraries(bench_features PRIVATE hopnav::surface_features hopnav::mesh benchmark::benchmark TBB::tbb hopnav_warnings)
target_compile_definitions(bench_features PRIVATE HOPNAV_SHAPES_DIR="${HOPNAV_SHAPES_DIR}")
