// Gravity benchmarks. Figures quoted in docs/performance.md come from:
//   build/bin/bench_gravity --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// Counters: face_evals_per_s = points x faces / second (per process; divide by threads for per core).
#include <benchmark/benchmark.h>
#include <oneapi/tbb/global_control.h>

#include <filesystem>

#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/raycast/scene.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/core/random.hpp"

using namespace hopnav;

namespace {

std::filesystem::path shape(const char* name) {
  const char* env = std::getenv("HOPNAV_SHAPES_DIR");
  return std::filesystem::path(env && *env ? env : HOPNAV_SHAPES_DIR) / name;
}

/// Points on a shell 1.05-2 x the bounding radius around the body (outside, like flight).
Points3 shell_points(const dynamics::PolyhedralGravity& g, int n) {
  const double radius = g.mesh().vertices.rowwise().norm().maxCoeff();
  core::Rng rng(3);
  Points3 p(n, 3);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d d(rng.normal(), rng.normal(), rng.normal());
    p.row(i) = (d.normalized() * radius * rng.uniform(1.05, 2.0)).transpose();
  }
  return p;
}

void exact_batch(benchmark::State& state, const char* file) {
  const auto path = shape(file);
  if (!std::filesystem::exists(path)) {
    state.SkipWithError("shape data not found");
    return;
  }
  const int threads = static_cast<int>(state.range(0));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  const dynamics::PolyhedralGravity g(mesh::load_mesh(path).mesh, 2000.0);
  const Points3 points = shell_points(g, 2000);
  Eigen::VectorXd u;
  Points3 a;
  for (auto _ : state) {
    g.evaluate_batch(points, u, a);
    benchmark::DoNotOptimize(u.data());
  }
  const double evals = static_cast<double>(points.rows()) * static_cast<double>(g.num_faces());
  state.counters["face_evals_per_s"] = benchmark::Counter(evals, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["face_evals_per_s_per_core"] =
      benchmark::Counter(evals / threads, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["faces"] = static_cast<double>(g.num_faces());
}

/// The q32 Itokawa, its cached field (built once per process) and 100,000 flight-region points.
struct CachedSetup {
  mesh::TriMesh body;
  std::unique_ptr<dynamics::PolyhedralGravity> exact;
  std::unique_ptr<dynamics::CachedField> cached;
  Points3 points;
};

const CachedSetup* cached_setup() {
  static std::unique_ptr<CachedSetup> setup = [] {
    auto s = std::make_unique<CachedSetup>();
    const auto path = shape("itokawa_gaskell_q32_12288f.obj");
    if (!std::filesystem::exists(path)) return std::unique_ptr<CachedSetup>();
    s->body = mesh::load_mesh(path).mesh;
    s->exact = std::make_unique<dynamics::PolyhedralGravity>(s->body, 1900.0);
    s->cached = std::make_unique<dynamics::CachedField>(*s->exact);
    const raycast::Scene scene(s->body);
    const mesh::Box3 box = mesh::bounding_box(s->body.vertices);
    const double top = s->cached->stats().altitude_m;
    core::Rng rng(5);
    s->points.resize(100000, 3);
    for (Eigen::Index n = 0; n < s->points.rows();) {
      const Eigen::Vector3d x(rng.uniform(box.min(0) - top, box.max(0) + top), rng.uniform(box.min(1) - top, box.max(1) + top),
                              rng.uniform(box.min(2) - top, box.max(2) + top));
      const double d = scene.closest_point(x)->signed_distance;
      if (d >= 0.1 && d <= top) s->points.row(n++) = x.transpose();
    }
    return s;
  }();
  return setup.get();
}

/// One U + g query per iteration, cycling through `points`; reports ns per query.
void time_queries(benchmark::State& state, const dynamics::GravityField& field, const Points3& points) {
  double sink = 0.0;
  Eigen::Index i = 0;
  for (auto _ : state) {
    double u = 0.0;
    Eigen::Vector3d g;
    field.potential_acceleration(points.row(i).transpose(), u, g);
    sink += u + g(0);
    if (++i == points.rows()) i = 0;
  }
  benchmark::DoNotOptimize(sink);
  state.counters["ns_per_query"] = benchmark::Counter(1e-9 * static_cast<double>(state.iterations()),
                                                       benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void cached_query(benchmark::State& state) {
  const CachedSetup* s = cached_setup();
  if (!s) {
    state.SkipWithError("shape data not found");
    return;
  }
  time_queries(state, *s->cached, s->points);
}

/// Queries as an integrator makes them: runs of 40 consecutive points 0.25 m apart from each
/// random point in a random direction, keeping only points the tables cover.
void cached_query_along_paths(benchmark::State& state) {
  const CachedSetup* s = cached_setup();
  if (!s) {
    state.SkipWithError("shape data not found");
    return;
  }
  static const Points3 path = [&] {
    std::vector<Eigen::Vector3d> pts;
    core::Rng rng(8);
    for (Eigen::Index i = 0; i < 5000; ++i) {
      const Eigen::Vector3d dir = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
      for (int k = 0; k < 40; ++k) {
        const Eigen::Vector3d x = s->points.row(i).transpose() + 0.25 * k * dir;
        if (s->cached->covers(x)) pts.push_back(x);
      }
    }
    Points3 p(static_cast<Eigen::Index>(pts.size()), 3);
    for (std::size_t k = 0; k < pts.size(); ++k) p.row(static_cast<Eigen::Index>(k)) = pts[k].transpose();
    return p;
  }();
  time_queries(state, *s->cached, path);
}

void exact_query(benchmark::State& state) {
  const CachedSetup* s = cached_setup();
  if (!s) {
    state.SkipWithError("shape data not found");
    return;
  }
  time_queries(state, *s->exact, s->points);
}

}  // namespace

BENCHMARK(cached_query)->Unit(benchmark::kNanosecond);
BENCHMARK(cached_query_along_paths)->Unit(benchmark::kNanosecond);
BENCHMARK(exact_query)->Unit(benchmark::kMicrosecond);

BENCHMARK_CAPTURE(exact_batch, itokawa_49152f, "itokawa_gaskell64q_49152f.ply")
    ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(exact_batch, itokawa_12288f, "itokawa_gaskell_q32_12288f.obj")
    ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(exact_batch, eros_1708f, "eros_thomas_1708f.txt")
    ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
