// Fitted Q-iteration at the size the issue names: 500,000 samples × 80 actions × 60 features.
// The data are synthetic (features uniform in [0, 1] like hopnav's normalized features, next
// states another row's features, rewards and terminal flags like a hop dataset's): the cost of
// an iteration depends only on the sizes.
#include <benchmark/benchmark.h>

#include "hopnav/core/random.hpp"
#include "hopnav/rl/fqi.hpp"

namespace {

hopnav::rl::FqiData synthetic(Eigen::Index n, Eigen::Index f, int actions) {
  hopnav::core::Rng rng(7);
  hopnav::rl::FqiData d;
  d.phi.resize(n, f);
  for (Eigen::Index j = 0; j < f; ++j) {
    for (Eigen::Index i = 0; i < n; ++i) d.phi(i, j) = j == 0 ? 1.0 : rng.uniform();
  }
  d.phi_next.resize(n, f);
  for (Eigen::Index i = 0; i < n; ++i) d.phi_next.row(i) = d.phi.row(static_cast<Eigen::Index>(rng.below(static_cast<std::uint64_t>(n))));
  d.action.resize(n);
  d.reward.resize(n);
  d.terminal.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    d.action(i) = static_cast<int>(rng.below(static_cast<std::uint64_t>(actions)));
    const double u = rng.uniform();
    d.terminal(i) = u < 0.05 ? 1 : 0;
    d.reward(i) = -0.1 * rng.uniform() + (u < 0.03 ? 1.0 : u < 0.05 ? -1.0 : 0.0);
  }
  d.actions = actions;
  return d;
}

/// Runs the fit under the benchmark's timing and reports its seconds per iteration and its setup
/// (counters s_per_iteration, setup_s).
void time_iterations(benchmark::State& state, const hopnav::rl::FqiData& data, const hopnav::rl::FqiOptions& o) {
  double setup = 0.0, per_iteration = 0.0;
  for (auto _ : state) {
    const hopnav::rl::FqiResult r = hopnav::rl::fitted_q_iteration(data, o);
    setup = r.setup_seconds;
    double sum = 0.0;
    for (const auto& it : r.history) sum += it.seconds;
    per_iteration = sum / static_cast<double>(r.history.size());
    benchmark::DoNotOptimize(r.theta.data());
  }
  state.counters["s_per_iteration"] = per_iteration;
  state.counters["setup_s"] = setup;
}

/// Seconds per FQI iteration (the factorizations once, outside the timing: they are reported as
/// the "setup_s" counter).
void BM_FqiIteration(benchmark::State& state) {
  const auto n = static_cast<Eigen::Index>(state.range(0));
  const auto f = static_cast<Eigen::Index>(state.range(1));
  const hopnav::rl::FqiData data = synthetic(n, f, 80);
  hopnav::rl::FqiOptions o;
  o.max_iterations = 10;
  o.tolerance = 1e-300;  // run all ten
  time_iterations(state, data, o);
}
BENCHMARK(BM_FqiIteration)->Args({500000, 60})->Args({500000, 30})->Args({100000, 60})->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(3)
    ->ReportAggregatesOnly(false);

/// The kernel averager on weights like geodesic-kernel:512's: an intercept column and 512
/// centres, each row's weight spread over `nonzero` consecutive centres from a random one (as
/// a kernel's neighbours are mostly close in the farthest-point order) and summing to 1.
void BM_KernelAveragerIteration(benchmark::State& state) {
  const auto n = static_cast<Eigen::Index>(state.range(0));
  const auto nonzero = static_cast<int>(state.range(1));
  constexpr Eigen::Index kCentres = 512;
  hopnav::rl::FqiData data = synthetic(n, 1, 80);
  hopnav::core::Rng rng(11);
  auto weights = [&](Eigen::MatrixXd& m) {
    m = Eigen::MatrixXd::Zero(n, kCentres + 1);
    m.col(0).setOnes();
    for (Eigen::Index i = 0; i < n; ++i) {
      double sum = 0.0;
      const auto c0 = static_cast<Eigen::Index>(rng.below(static_cast<std::uint64_t>(kCentres)));
      for (int k = 0; k < nonzero; ++k) {
        const Eigen::Index c = 1 + (c0 + k) % kCentres;
        const double w = rng.uniform() + 1e-3;
        m(i, c) += w;
        sum += w;
      }
      m.row(i).tail(kCentres) /= sum;
    }
  };
  weights(data.phi);
  weights(data.phi_next);
  hopnav::rl::FqiOptions o;
  o.method = hopnav::rl::FqiOptions::Method::averager;
  o.standardize = o.pooled_shrinkage = o.cross_fit = false;
  o.ridge = 0.1;
  o.max_iterations = 10;
  o.tolerance = 1e-300;
  time_iterations(state, data, o);
}
BENCHMARK(BM_KernelAveragerIteration)->Args({500000, 24})->Args({500000, 48})->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(3);

}  // namespace

BENCHMARK_MAIN();
