// Surface-feature benchmark: the preprocessing stages of surface_features and feature-map
// evaluation, the timings the unit tests used to print. The table in docs/performance.md comes from
//   build/bin/bench_features   (one run; add --benchmark_repetitions=3 for medians)
// Stages on the full-resolution Itokawa (Gaskell 64q, 49,152 faces, 1900 kg/m^3, 12.1324 h);
// feature maps on the q32 model (12,288 faces), 500,000 surface states. Without the shape data
// the benchmarks skip, saying why.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>

#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/mesh/surface_sampling.hpp"
#include "hopnav/surface_features/body.hpp"
#include "hopnav/surface_features/feature_map.hpp"
#include "hopnav/surface_features/geodesics.hpp"
#include "hopnav/surface_features/multiscale.hpp"
#include "hopnav/surface_features/parametrization.hpp"
#include "hopnav/surface_features/spectral.hpp"
#include "hopnav/surface_features/surface_fields.hpp"

using namespace hopnav;
using namespace hopnav::surface_features;

namespace {

std::filesystem::path shape(const char* name) {
  const char* env = std::getenv("HOPNAV_SHAPES_DIR");
  return std::filesystem::path(env && *env ? env : HOPNAV_SHAPES_DIR) / name;
}

const dynamics::Rotation kSpin = dynamics::Rotation::from_period(12.1324 * 3600.0);

/// The 64q Itokawa mesh, or null without the shape data.
const mesh::TriMesh* itokawa64q() {
  static const std::unique_ptr<mesh::TriMesh> m = []() -> std::unique_ptr<mesh::TriMesh> {
    const auto path = shape("itokawa_gaskell64q_49152f.ply");
    if (!std::filesystem::exists(path)) return nullptr;
    return std::make_unique<mesh::TriMesh>(mesh::load_mesh(path).mesh);
  }();
  return m.get();
}

/// The q32 Itokawa as a Body with its surface data (32 eigenfunctions), or null.
std::shared_ptr<const Body> itokawa_q32() {
  static const std::shared_ptr<const Body> body = []() -> std::shared_ptr<const Body> {
    const auto path = shape("itokawa_gaskell_q32_12288f.obj");
    if (!std::filesystem::exists(path)) return nullptr;
    const mesh::TriMesh m = mesh::load_mesh(path).mesh;
    BodyParameters p;
    p.density_kg_m3 = 1900.0;
    p.G = dynamics::kGravitationalConstant;
    p.period_s = 12.1324 * 3600.0;
    const dynamics::PolyhedralGravity field(m, p.density_kg_m3, p.G);
    SurfaceDataOptions options;
    options.spectral.count = 32;
    return Body::create(p, compute_surface_data(m, field, kSpin, options));
  }();
  return body;
}

#define HOPNAV_MESH_OR_SKIP(var)                                                              \
  const mesh::TriMesh* var = itokawa64q();                                                    \
  if (!var) {                                                                                 \
    state.SkipWithError("shape data not found: itokawa_gaskell64q_49152f.ply (set HOPNAV_SHAPES_DIR)"); \
    return;                                                                                   \
  }

void BM_SlopeFieldsExact(benchmark::State& state) {
  HOPNAV_MESH_OR_SKIP(m);
  const dynamics::PolyhedralGravity field(*m, 1900.0);
  for (auto _ : state) benchmark::DoNotOptimize(compute_slope_fields(*m, field, kSpin).slope_deg.data());
}
BENCHMARK(BM_SlopeFieldsExact)->Unit(benchmark::kSecond)->Iterations(1);

void BM_MultiscaleNormalsAndRoughness(benchmark::State& state) {
  HOPNAV_MESH_OR_SKIP(m);
  const dynamics::PolyhedralGravity field(*m, 1900.0);
  const SlopeFields f = compute_slope_fields(*m, field, kSpin);
  for (auto _ : state) {
    benchmark::DoNotOptimize(jet_normals(*m, f.normal, {}).size());
    benchmark::DoNotOptimize(roughness(*m, f.normal, {}).plane_residual.data());
  }
}
BENCHMARK(BM_MultiscaleNormalsAndRoughness)->Unit(benchmark::kSecond)->Iterations(1);

/// The heat method's factorization (setup) and then one source's distances.
void BM_HeatMethodSetup(benchmark::State& state) {
  HOPNAV_MESH_OR_SKIP(m);
  for (auto _ : state) {
    GeodesicSolver solver(*m);
    benchmark::DoNotOptimize(&solver);
  }
}
BENCHMARK(BM_HeatMethodSetup)->Unit(benchmark::kSecond)->Iterations(1);

void BM_HeatMethodOneSource(benchmark::State& state) {
  HOPNAV_MESH_OR_SKIP(m);
  GeodesicSolver solver(*m);
  std::int32_t source = 17;
  for (auto _ : state) {
    benchmark::DoNotOptimize(solver.distances_from(source).data());
    source = static_cast<std::int32_t>((source + 1) % m->num_vertices());
  }
}
BENCHMARK(BM_HeatMethodOneSource)->Unit(benchmark::kMillisecond);

void BM_LaplacianEigenpairs64(benchmark::State& state) {
  HOPNAV_MESH_OR_SKIP(m);
  for (auto _ : state) benchmark::DoNotOptimize(laplacian_eigenfunctions(*m).eigenvalues.data());
}
BENCHMARK(BM_LaplacianEigenpairs64)->Unit(benchmark::kSecond)->Iterations(1);

void BM_Parametrization(benchmark::State& state) {
  HOPNAV_MESH_OR_SKIP(m);
  for (auto _ : state) benchmark::DoNotOptimize(parametrize(*m).corner_uv.data());
}
BENCHMARK(BM_Parametrization)->Unit(benchmark::kSecond)->Iterations(1);

/// FeatureMap::evaluate on 500,000 surface states (the feature test's 72-feature spec).
void BM_FeatureMapEvaluate500k(benchmark::State& state) {
  const auto body = itokawa_q32();
  if (!body) {
    state.SkipWithError("shape data not found: itokawa_gaskell_q32_12288f.obj (set HOPNAV_SHAPES_DIR)");
    return;
  }
  const std::vector<Site> sites = {{Eigen::Vector3d(-200, 0, 60), 15.0}, {Eigen::Vector3d(150, -20, 40), 10.0}};
  const FeatureMap map("xyz-monomials:3+euclid-sites+geodesic-sites+laplacian:16+slope+slope-multiscale+roughness+geopotential+"
                       "uv-monomials:2+pca:4(xyz-monomials:2+slope-multiscale)",
                       body, sites);
  const Points3 states = mesh::sample_surface(body->mesh(), 500000, 4).points;
  for (auto _ : state) benchmark::DoNotOptimize(map.evaluate(states).data());
  state.counters["features"] = static_cast<double>(map.size());
  state.counters["states_per_s"] = benchmark::Counter(500000.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FeatureMapEvaluate500k)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
