# libFuzzer targets for every reader hopnav has (see scripts/fuzz.sh and docs/robustness.md).
#
# Configured on its own with clang and -DHOPNAV_FUZZ=ON. The sources that read input files are
# compiled again here with libFuzzer's coverage instrumentation, AddressSanitizer and UBSan; the
# rest comes from the static libraries of the normal (GCC) build in HOPNAV_FUZZ_LINK_BUILD, whose
# copies of those sources are never pulled in (every symbol they define is defined here first).
# Instrumenting only the readers keeps this build to minutes: CGAL and PCL code compiled with
# the sanitizers took over 50 minutes on two cores.
set(HOPNAV_FUZZ_LINK_BUILD "${PROJECT_SOURCE_DIR}/build" CACHE PATH "The normal build whose libraries the fuzz targets link")
set(link_build ${HOPNAV_FUZZ_LINK_BUILD})
foreach(m rl surface_features dynamics viz raycast mesh core)
  if(NOT EXISTS ${link_build}/${m}/libhopnav_${m}.a)
    message(FATAL_ERROR "fuzz: ${link_build}/${m}/libhopnav_${m}.a not found: build hopnav first (scripts/setup.sh)")
  endif()
endforeach()

add_library(hopnav_fuzz_readers OBJECT
  ${PROJECT_SOURCE_DIR}/mesh/src/assimp_io.cpp
  ${PROJECT_SOURCE_DIR}/mesh/src/field_ply.cpp
  ${PROJECT_SOURCE_DIR}/core/src/file_io.cpp
  ${PROJECT_SOURCE_DIR}/mesh/src/format_checks.cpp
  ${PROJECT_SOURCE_DIR}/core/src/hdf5_file.cpp
  ${PROJECT_SOURCE_DIR}/mesh/src/isolated.cpp
  ${PROJECT_SOURCE_DIR}/core/src/limits.cpp
  ${PROJECT_SOURCE_DIR}/mesh/src/load.cpp
  ${PROJECT_SOURCE_DIR}/mesh/src/parsers.cpp
  ${PROJECT_SOURCE_DIR}/mesh/src/ply_format.cpp
  ${PROJECT_SOURCE_DIR}/mesh/src/point_cloud.cpp
  ${PROJECT_SOURCE_DIR}/mesh/src/tri_mesh.cpp
  ${PROJECT_SOURCE_DIR}/dynamics/src/cached_field.cpp
  ${PROJECT_SOURCE_DIR}/dynamics/src/cached_field_io.cpp
  ${PROJECT_SOURCE_DIR}/dynamics/src/polyhedral_gravity.cpp
  ${PROJECT_SOURCE_DIR}/surface_features/src/body_file.cpp
  ${PROJECT_SOURCE_DIR}/rl/src/figures.cpp
  ${PROJECT_SOURCE_DIR}/rl/src/hop_dataset.cpp
  ${PROJECT_SOURCE_DIR}/rl/src/localization.cpp
  ${PROJECT_SOURCE_DIR}/rl/src/policy_file.cpp
  ${PROJECT_SOURCE_DIR}/rl/src/scenario.cpp)
option(HOPNAV_FUZZ_COVERAGE "Also instrument for source-based coverage (scripts/fuzz_coverage.sh)" OFF)
set(instrument -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1)
set(coverage)
if(HOPNAV_FUZZ_COVERAGE)
  set(coverage -fprofile-instr-generate -fcoverage-mapping)
endif()
list(APPEND instrument ${coverage})
target_compile_options(hopnav_fuzz_readers PUBLIC ${instrument})
target_include_directories(hopnav_fuzz_readers PUBLIC
  ${PROJECT_SOURCE_DIR}/core/include ${PROJECT_SOURCE_DIR}/mesh/include ${PROJECT_SOURCE_DIR}/raycast/include ${PROJECT_SOURCE_DIR}/viz/include ${PROJECT_SOURCE_DIR}/dynamics/include
  ${PROJECT_SOURCE_DIR}/surface_features/include ${PROJECT_SOURCE_DIR}/rl/include ${link_build}/generated/include)
target_link_libraries(hopnav_fuzz_readers PUBLIC Eigen3::Eigen hopnav_warnings
  PRIVATE assimp::assimp hopnav_pcl hopnav_hdf5 TBB::tbb tomlplusplus::tomlplusplus fmt::fmt nlohmann_json::nlohmann_json)
target_compile_definitions(hopnav_fuzz_readers PRIVATE CGAL_LINKED_WITH_TBB)

function(hopnav_fuzz_target name source)
  add_executable(fuzz_${name} ${source})
  target_link_libraries(fuzz_${name} PRIVATE hopnav_fuzz_readers
    ${link_build}/rl/libhopnav_rl.a ${link_build}/surface_features/libhopnav_surface_features.a
    ${link_build}/dynamics/libhopnav_dynamics.a ${link_build}/viz/libhopnav_viz.a ${link_build}/raycast/libhopnav_raycast.a ${link_build}/mesh/libhopnav_mesh.a ${link_build}/core/libhopnav_core.a
    CGAL::CGAL embree assimp::assimp hopnav_pcl hopnav_stb hopnav_hdf5 TBB::tbb tomlplusplus::tomlplusplus fmt::fmt Spectra::Spectra mvec ${ARGN})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined ${coverage})
endfunction()

# The hand-written shape parsers, called directly.
foreach(parser pds_tab plate tetgen icq)
  hopnav_fuzz_target(${parser} fuzz_${parser}.cpp)
endforeach()

# load_mesh on every format hopnav hands to assimp.
foreach(ext obj ply stl off gltf glb)
  hopnav_fuzz_target(mesh_${ext} fuzz_file.cpp)
  target_compile_definitions(fuzz_mesh_${ext} PRIVATE HOPNAV_FUZZ_READER="mesh" HOPNAV_FUZZ_EXT="${ext}")
endforeach()

# The other file readers: NAME:READER:EXTENSION.
foreach(spec field_ply:field_ply:ply point_cloud_pcd:point_cloud:pcd point_cloud_ply:point_cloud:ply scenario:scenario:toml
             points_csv:points_csv:csv paths_csv:paths_csv:csv localization_csv:localization_map:csv)
  string(REPLACE ":" ";" parts ${spec})
  list(GET parts 0 name)
  list(GET parts 1 reader)
  list(GET parts 2 ext)
  hopnav_fuzz_target(${name} fuzz_file.cpp)
  target_compile_definitions(fuzz_${name} PRIVATE HOPNAV_FUZZ_READER="${reader}" HOPNAV_FUZZ_EXT="${ext}")
endforeach()

# Body, sample and policy files: structure-aware mutations of a template (h5_mutator.hpp).
foreach(kind body samples policy)
  hopnav_fuzz_target(${kind}_h5 fuzz_h5.cpp)
  target_compile_definitions(fuzz_${kind}_h5 PRIVATE HOPNAV_FUZZ_KIND="${kind}")
endforeach()
