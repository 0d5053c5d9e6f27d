// libFuzzer target: one of hopnav's file readers (HOPNAV_FUZZ_READER) on the fuzzer's bytes,
// written to a file with the reader's extension (HOPNAV_FUZZ_EXT) and read exactly as the
// commands read it:
//   mesh        load_mesh — the format checks, then assimp in its child process (PCL for a PLY
//               assimp declines): what `hopnav info`, `convert` and `preprocess` do
//   field_ply   load_ply_with_fields (the PLY of `hopnav export --out F.ply`)
//   point_cloud load_point_cloud (`hopnav convert` of a .pcd or point-only .ply)
//   scenario    scenario_names and load_scenario (every --scenario FILE.toml)
//   points_csv  read_points_csv (`hopnav gravity --points`)
//   paths_csv   load_paths_csv (`hopnav render --paths`)
//   localization_map read_localization_map (`hopnav evaluate --localization-map`), for 1000 facets
#include <string>

#include "fuzz_support.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/mesh/point_cloud.hpp"
#include "hopnav/mesh/textured_export.hpp"
#include "hopnav/rl/figures.hpp"
#include "hopnav/rl/localization.hpp"
#include "hopnav/rl/scenario.hpp"

namespace {

void check_mesh(const hopnav::mesh::TriMesh& m) {
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      if (m.faces(f, c) < 0 || m.faces(f, c) >= m.num_vertices()) __builtin_trap();
    }
  }
  if (!m.vertices.allFinite()) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  hopnav::fuzz::set_limits();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace hopnav;
  static const std::filesystem::path path = fuzz::scratch(std::string("input.") + HOPNAV_FUZZ_EXT);
  static const std::string reader = HOPNAV_FUZZ_READER;
  fuzz::write_bytes(path, data, size);
  fuzz::expect_clean(path.string(), [&] {
    if (reader == "mesh") {
      check_mesh(mesh::load_mesh(path).mesh);
    } else if (reader == "field_ply") {
      mesh::VertexFieldTable fields;
      const mesh::TriMesh m = mesh::load_ply_with_fields(path, fields);
      check_mesh(m);
      if (fields.values.rows() != m.num_vertices() || fields.values.cols() != static_cast<Eigen::Index>(fields.names.size())) __builtin_trap();
    } else if (reader == "point_cloud") {
      if (!mesh::load_point_cloud(path).points.allFinite()) __builtin_trap();
    } else if (reader == "scenario") {
      for (const std::string& name : rl::scenario_names(path)) (void)rl::load_scenario(path.string() + ":" + name);
      (void)rl::load_scenario(path.string());
    } else if (reader == "points_csv") {
      if (!core::read_points_csv(path).allFinite()) __builtin_trap();
    } else if (reader == "localization_map") {
      const Eigen::VectorXd sigma = rl::read_localization_map(path, 1000, 1.0);
      if (sigma.size() != 1000 || !sigma.allFinite() || !(sigma.minCoeff() > 0.0)) __builtin_trap();
    } else if (reader == "paths_csv") {
      for (const auto& p : rl::load_paths_csv(path)) {
        if (!p.allFinite()) __builtin_trap();
      }
    }
  });
  return 0;
}
