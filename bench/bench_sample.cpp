// Sampling benchmark: `hopnav sample`'s work on a preprocessed body file, without the CLI.
// Figures in docs/performance.md come from:
//   HOPNAV_BODY_FILE=itokawa49k.h5 build/bin/bench_sample --benchmark_repetitions=3
// (itokawa49k.h5 = hopnav preprocess itokawa_gaskell64q_49152f.ply --density 1900
// --period-hours 12.1324). Without HOPNAV_BODY_FILE the benchmarks skip, saying why.
#include <benchmark/benchmark.h>
#include <oneapi/tbb/global_control.h>

#include <cstdlib>
#include <filesystem>

#include "hopnav/rl/hop_dataset.hpp"
#include "hopnav/surface_features/body.hpp"

using namespace hopnav;

namespace {

struct Opened {
  std::shared_ptr<const surface_features::Body> body;
  std::shared_ptr<const dynamics::HopSimulator> sim;
  rl::ActionGrid grid;
};

const Opened* body() {
  static std::unique_ptr<Opened> b = []() -> std::unique_ptr<Opened> {
    const char* path = std::getenv("HOPNAV_BODY_FILE");
    if (!path || !*path || !std::filesystem::exists(path)) return nullptr;
    auto s = std::make_unique<Opened>();
    s->body = surface_features::Body::open(path);
    if (!s->body->cached_field()) return nullptr;
    s->sim = s->body->simulator();
    s->grid = rl::default_action_grid(s->body->data());
    return s;
  }();
  return b.get();
}

/// One 4096-sample chunk (start draw, hop, packing) on `threads` threads; counter: samples/s.
void BM_SampleChunk(benchmark::State& state) {
  const Opened* b = body();
  if (!b) {
    state.SkipWithError("set HOPNAV_BODY_FILE to a body file with a cached field (hopnav preprocess)");
    return;
  }
  const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  rl::SampleOptions o;
  o.count = 1 << 30;
  o.seed = 1;
  std::int64_t first = 0, done = 0;
  for (auto _ : state) {
    const rl::HopSamples s = rl::simulate_samples(*b->sim, b->body->data(), b->grid, o, first, 4096);
    benchmark::DoNotOptimize(s.end.data());
    first += 4096;
    done += 4096;
  }
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(done), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SampleChunk)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(5.0);

/// A whole run of 50,000 samples through run_sampling: chunks written atomically, merged, the
/// output file written (into a scratch folder); counter: samples/s including the writing.
void BM_RunSampling(benchmark::State& state) {
  const Opened* b = body();
  if (!b) {
    state.SkipWithError("set HOPNAV_BODY_FILE to a body file with a cached field (hopnav preprocess)");
    return;
  }
  const auto dir = std::filesystem::temp_directory_path() / "hopnav_bench_sample";
  std::filesystem::create_directories(dir);
  rl::SampleOptions o;
  o.count = 50000;
  o.seed = 3;
  std::int64_t done = 0;
  for (auto _ : state) {
    rl::run_sampling(*b->sim, b->body->data(), b->grid, o, dir / "samples.h5", false, {});
    done += o.count;
  }
  std::filesystem::remove_all(dir);
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(done), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RunSampling)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
