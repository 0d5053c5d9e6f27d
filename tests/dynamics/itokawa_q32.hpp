#pragma once
// The q32 Itokawa at 1900 kg/m³ and 12.1324 h, its exact and cached fields, built once per test
// process (the cached field's build is the slow part) and shared by every test that needs them.
#include <memory>

#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/dynamics/rotation.hpp"
#include "hopnav/mesh/load.hpp"
#include "test_support.hpp"

namespace hopnav::test {

struct ItokawaQ32 {
  mesh::TriMesh body;
  std::unique_ptr<dynamics::PolyhedralGravity> exact;
  std::unique_ptr<dynamics::CachedField> cached;
  dynamics::Rotation spin = dynamics::Rotation::from_period(12.1324 * 3600.0);
};

/// Null when the shape data are absent.
inline const ItokawaQ32* itokawa_q32() {
  static const std::unique_ptr<ItokawaQ32> instance = []() -> std::unique_ptr<ItokawaQ32> {
    const auto path = shapes_dir() / "itokawa_gaskell_q32_12288f.obj";
    if (!std::filesystem::exists(path)) return nullptr;
    auto s = std::make_unique<ItokawaQ32>();
    s->body = mesh::load_mesh(path).mesh;
    s->exact = std::make_unique<dynamics::PolyhedralGravity>(s->body, 1900.0);
    dynamics::CachedFieldOptions options;  // defaults, with the tables extended to the escape radius as for sampling
    options.outer_radius_m = -1.0;
    s->cached = std::make_unique<dynamics::CachedField>(*s->exact, options);
    const dynamics::CachedFieldStats& st = s->cached->stats();
    std::printf("[q32 Itokawa cached field: %lld nodes, %lld Hermite cells, %lld fitted cells (%lld splits), %lld hanging nodes, "
                "%.1f MB, built in %.1f s (tree %.1f, nodes %.1f, fits %.1f; kernel %s)]\n",
                static_cast<long long>(st.nodes), static_cast<long long>(st.hermite_cells), static_cast<long long>(st.fitted_cells),
                static_cast<long long>(st.split_fits), static_cast<long long>(st.hanging_nodes), static_cast<double>(st.bytes) / 1e6,
                st.build_seconds, st.tree_seconds, st.node_seconds, st.fit_seconds, dynamics::PolyhedralGravity::kernel_name());
    return s;
  }();
  return instance.get();
}

#define HOPNAV_ITOKAWA_OR_SKIP(var)                                                             \
  const ::hopnav::test::ItokawaQ32* var = ::hopnav::test::itokawa_q32();                        \
  if (!var) GTEST_SKIP() << "shape data not found: itokawa_gaskell_q32_12288f.obj (set HOPNAV_SHAPES_DIR)";

}  // namespace hopnav::test
