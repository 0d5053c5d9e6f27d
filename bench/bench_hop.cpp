// Hop simulator benchmark. Figures quoted in docs/performance.md come from:
//   build/bin/bench_hop --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
// Contact and gravity on the full-resolution Itokawa (Gaskell 64q, 49,152 faces): the cached field
// of that mesh (1900 kg/m^3, default options, tables out to the escape radius; built once, about
// 4 minutes on 2 cores), 12.1324 h spin about +z. One thread: the counters are per core. (The
// contact mesh must be the gravity mesh: inside the polyhedron the cached field is not valid.)
#include <benchmark/benchmark.h>
#include <oneapi/tbb/global_control.h>

#include <chrono>
#include <filesystem>
#include <map>

#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/dynamics/hop.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/mesh/remesh.hpp"
#include "hopnav/core/random.hpp"
#include "hopnav/mesh/surface_sampling.hpp"
#include "hopnav/raycast/scene.hpp"

using namespace hopnav;

namespace {

std::filesystem::path shape(const char* name) {
  const char* env = std::getenv("HOPNAV_SHAPES_DIR");
  return std::filesystem::path(env && *env ? env : HOPNAV_SHAPES_DIR) / name;
}

struct HopSetup {
  mesh::TriMesh contact;
  std::unique_ptr<dynamics::PolyhedralGravity> exact;
  std::unique_ptr<dynamics::CachedField> cached;
  std::unique_ptr<dynamics::HopSimulator> sim;
  std::vector<dynamics::RestPoint> starts;
  std::vector<double> headings, speeds;
};

/// The same solid with each triangle split into 4^levels by edge midpoints (786k faces at 2,
/// 3.1M at 3): the cached field stays exact for it, so only the contact search sees more facets.
struct FineContact {
  mesh::TriMesh mesh;
  std::unique_ptr<dynamics::HopSimulator> sim;
  std::vector<dynamics::RestPoint> starts;
};

const HopSetup* hop_setup() {
  static std::unique_ptr<HopSetup> setup = [] {
    const auto path = shape("itokawa_gaskell64q_49152f.ply");
    if (!std::filesystem::exists(path)) return std::unique_ptr<HopSetup>();
    auto s = std::make_unique<HopSetup>();
    s->contact = mesh::load_mesh(path).mesh;
    s->exact = std::make_unique<dynamics::PolyhedralGravity>(s->contact, 1900.0);
    dynamics::CachedFieldOptions options;
    options.outer_radius_m = -1.0;
    s->cached = std::make_unique<dynamics::CachedField>(*s->exact, options);
    s->sim = std::make_unique<dynamics::HopSimulator>(s->contact, *s->cached, dynamics::Rotation::from_period(12.1324 * 3600.0));
    const Points3 p = mesh::sample_surface(s->contact, 400, 17).points;
    // The reference work's action set: 8 headings x speeds up to about 80 % of escape speed.
    core::Rng rng(23);
    for (Eigen::Index i = 0; i < p.rows(); ++i) {
      s->starts.push_back(s->sim->rest_point_near(p.row(i).transpose()));
      s->headings.push_back(45.0 * static_cast<double>(rng.below(8)));
      s->speeds.push_back(rng.uniform(0.01, 0.14));
    }
    return s;
  }();
  return setup.get();
}


const FineContact* fine_contact(int levels) {
  static std::map<int, std::unique_ptr<FineContact>> cache;
  auto& slot = cache[levels];
  if (!slot) {
    const HopSetup* s = hop_setup();
    slot = std::make_unique<FineContact>();
    mesh::SubdivideOptions o;
    o.levels = levels;
    o.smooth = false;
    slot->mesh = mesh::subdivide_mesh(s->contact, o);
    slot->sim = std::make_unique<dynamics::HopSimulator>(slot->mesh, *s->cached, s->sim->rotation());
    for (const auto& r : s->starts) slot->starts.push_back(slot->sim->rest_point_near(r.surface));
  }
  return slot.get();
}

/// Whole hops, rest to rest, one thread. The step cost is hop time over integration steps
/// (everything included: field, integrator, contact search, bounces); the floor is one raw
/// Embree segment query over the chords those same hops produced, timed in the same run.
void hops(benchmark::State& state) {
  const HopSetup* s = hop_setup();
  if (!s) {
    state.SkipWithError("shape data not found");
    return;
  }
  const int levels = static_cast<int>(state.range(0));
  const FineContact* fine = levels > 0 ? fine_contact(levels) : nullptr;
  const dynamics::HopSimulator& sim = fine ? *fine->sim : *s->sim;
  const std::vector<dynamics::RestPoint>& starts = fine ? fine->starts : s->starts;
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
  // Chords of real hops for the raw-query floor.
  static std::map<int, std::pair<Points3, Points3>> chord_cache;
  if (!chord_cache.count(levels)) chord_cache[levels] = [&] {
    dynamics::HopOptions o;
    o.record_path = true;
    const dynamics::HopSimulator recorder(fine ? fine->mesh : s->contact, *s->cached, s->sim->rotation(), o);
    std::vector<Eigen::Vector3d> a, b;
    for (std::size_t i = 0; i < 50; ++i) {
      const auto r = recorder.hop(starts[i], s->headings[i], s->speeds[i], 5, i);
      for (Eigen::Index k = 1; k < r.path.rows(); ++k) {
        a.emplace_back(r.path.row(k - 1).tail<3>().transpose());
        b.emplace_back(r.path.row(k).tail<3>().transpose());
      }
    }
    Points3 from(static_cast<Eigen::Index>(a.size()), 3), to(static_cast<Eigen::Index>(a.size()), 3);
    for (std::size_t k = 0; k < a.size(); ++k) {
      from.row(static_cast<Eigen::Index>(k)) = a[k].transpose();
      to.row(static_cast<Eigen::Index>(k)) = b[k].transpose();
    }
    return std::make_pair(from, to);
  }();
  const auto& chords = chord_cache[levels];
  long total_hops = 0, steps = 0, queries = 0, clearance = 0;
  double hop_seconds = 0.0, query_seconds = 0.0;
  long raw_queries = 0;
  std::size_t next = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < 20; ++k, ++next) {
      const std::size_t i = next % starts.size();
      const auto r = sim.hop(starts[i], s->headings[i], s->speeds[i], 1, next);
      steps += r.integration_steps;
      queries += r.segment_queries;
      clearance += r.clear_steps;
      ++total_hops;
    }
    const auto t1 = std::chrono::steady_clock::now();
    int hits = 0;
    for (Eigen::Index k = 0; k < chords.first.rows(); ++k) {
      hits += sim.scene().first_hit(chords.first.row(k).transpose(), chords.second.row(k).transpose()).has_value();
    }
    benchmark::DoNotOptimize(hits);
    const auto t2 = std::chrono::steady_clock::now();
    hop_seconds += std::chrono::duration<double>(t1 - t0).count();
    query_seconds += std::chrono::duration<double>(t2 - t1).count();
    raw_queries += chords.first.rows();
  }
  const double step_ns = 1e9 * hop_seconds / static_cast<double>(steps);
  const double query_ns = 1e9 * query_seconds / static_cast<double>(raw_queries);
  state.counters["hops_per_s_per_core"] = static_cast<double>(total_hops) / hop_seconds;
  state.counters["steps_per_hop"] = static_cast<double>(steps) / static_cast<double>(total_hops);
  state.counters["queries_per_step"] = static_cast<double>(queries) / static_cast<double>(steps);
  state.counters["clear_step_fraction"] = static_cast<double>(clearance) / static_cast<double>(steps);
  state.counters["ns_per_step"] = step_ns;
  state.counters["ns_per_raw_query"] = query_ns;
  state.counters["step_over_query"] = step_ns / query_ns;
  state.counters["contact_faces"] = static_cast<double>(sim.scene().mesh().num_faces());
}

}  // namespace

// Argument: midpoint-subdivision levels of the contact mesh (0: the 49k model itself).
BENCHMARK(hops)->Arg(0)->Arg(2)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
