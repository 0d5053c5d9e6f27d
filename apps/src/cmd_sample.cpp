// hopnav sample BODY: a Monte Carlo hop dataset, chunk by chunk, resumable, deterministic.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>

#include <mpi.h>

#include <fmt/format.h>

#include "body_context.hpp"
#include "cli.hpp"
#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/rl/hop_dataset.hpp"
#include "hopnav/rl/scenario.hpp"
#include "hopnav/surface_features/body_file.hpp"

namespace hopnav::app {
namespace {

struct SampleArgs {
  std::string body, out;
  ThreadsOption threads;
  PhysicsOptions physics;
  std::int64_t n = 0, chunk = 4096;
  std::uint64_t seed = 1;
  double flat_bias_deg = 0.0;
  int headings = 8, speeds = 10;
  bool resume = false, quiet = false;
  std::vector<std::string> regions;
  std::string focus;
  double focus_share = 0.125;
  FocusSitesOption focus_sites;
};

/// MPI for the length of a command, only when a launcher (mpirun, srun) started this process: a
/// plain `hopnav sample` never touches MPI.
class MpiSession {
 public:
  MpiSession() {
    const bool launched = std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK");
    if (!launched) return;
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    active_ = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  ~MpiSession() {
    if (active_) MPI_Finalize();
  }
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  [[nodiscard]] int rank() const { return rank_; }
  [[nodiscard]] int size() const { return size_; }
  void barrier() const {
    if (active_) MPI_Barrier(MPI_COMM_WORLD);
  }
  /// A failing rank must not leave the others waiting at a barrier.
  [[noreturn]] void abort(const std::string& message) const {
    std::fprintf(stderr, "hopnav: error: %s\n", message.c_str());
    if (active_) MPI_Abort(MPI_COMM_WORLD, 1);
    std::exit(1);
  }

 private:
  bool active_ = false;
  int rank_ = 0, size_ = 1;
};

}  // namespace

Command add_sample(CLI::App& root) {
  auto a = std::make_shared<SampleArgs>();
  CLI::App* app = root.add_subcommand("sample", "Simulate a Monte Carlo hop dataset from a body file (resumable, deterministic)");
  app->add_option("body", a->body, "Body file from hopnav preprocess")->required();
  app->add_option("--n", a->n, "Number of samples")->required()->check(CLI::PositiveNumber);
  app->add_option("--seed", a->seed, "Seed: sample i is a pure function of (seed, i)")->default_val(1);
  app->add_option("--out", a->out, "Sample file (HDF5, layout in docs/formats.md)")->required();
  app->add_option("--chunk", a->chunk, "Samples per chunk (unit of saving and resuming)")->default_val(4096)->check(CLI::PositiveNumber);
  app->add_option("--flat-bias-deg", a->flat_bias_deg, "Weight start states by exp(-slope/B) (0: area-uniform)")->check(finite_number())->default_val(0.0)
      ->check(CLI::NonNegativeNumber);
  app->add_option("--headings", a->headings, "Hop directions in the action grid")->default_val(8)->check(CLI::Range(1, 360));
  app->add_option("--speeds", a->speeds, "Hop speeds in the action grid (5-80 % of the surface escape speed)")->default_val(10)
      ->check(CLI::Range(1, 1000));
  app->add_option("--region", a->regions, "x,y,z,radius,weight [m]: multiply the start-state density in that ball (repeatable)");
  app->add_option("--focus", a->focus,
                  "Scenario file (FILE.toml, or FILE.toml:NAME for one): start --focus-share of the hops within 3 goal radii of each "
                  "scenario start and goal (--focus-sites; rl::focus_regions)");
  a->focus_sites.add_to(*app, "Where the --focus balls lie: starts+goals, or starts (0.11's rule)")->needs("--focus");
  // Assumption, not a published figure: one eighth per start was the one value tried
  // (docs/learning.md "Focused data").
  app->add_option("--focus-share", a->focus_share, "Share of the starts in each --focus ball")->check(CLI::Range(0.0, 0.45))->default_val(0.125)->needs("--focus");
  app->add_flag("--resume", a->resume, "Keep the chunks an interrupted run finished and do the rest");
  app->add_flag("--quiet", a->quiet, "No progress line");
  a->physics.add_to(*app);
  a->threads.add_to(*app);
  return {app, [a] {
            require_output_folder(a->out);
            const MpiSession mpi;
            ThreadLimit limit(a->threads.threads);
            if (mpi.size() > 1) status("rank " + std::to_string(mpi.rank()) + " of " + std::to_string(mpi.size()));
            const auto opened = surface_features::Body::open(a->body);
            const surface_features::BodyFile& body = opened->file();
            const auto simulator = simulator_of(*opened, a->physics.apply({}));
            const dynamics::HopSimulator& sim = *simulator;
            const rl::ActionGrid grid = rl::default_action_grid(body.data, a->headings, a->speeds);
            char line[200];
            std::snprintf(line, sizeof line, "%d headings x %d speeds from %.4f to %.4f m/s; %lld samples in chunks of %lld", grid.headings,
                          grid.speeds, grid.v_min_m_s, grid.v_max_m_s, static_cast<long long>(a->n), static_cast<long long>(a->chunk));
            status(line);
            rl::SampleOptions options;
            options.count = a->n;
            options.seed = a->seed;
            options.chunk = a->chunk;
            options.flat_bias_deg = a->flat_bias_deg;
            for (const std::string& text : a->regions) {
              const Eigen::VectorXd r = parse_numbers(text, 5, "--region");
              options.regions.push_back({Eigen::Vector3d(r(0), r(1), r(2)), r(3), r(4)});
            }
            if (!a->focus.empty()) {
              std::vector<rl::Scenario> scenarios;
              if (std::filesystem::is_regular_file(a->focus)) {
                for (const std::string& name : rl::scenario_names(a->focus)) scenarios.push_back(rl::load_scenario(a->focus + ":" + name));
              } else {
                scenarios.push_back(rl::load_scenario(a->focus));
              }
              for (const rl::Scenario& s : scenarios) rl::check_scenario_body(s, opened->parameters().source_file);
              for (const rl::RegionWeight& r : rl::focus_regions(body.data.mesh, scenarios, a->focus_share, a->focus_sites.sites())) {
                const std::string ball = fmt::format("{:.1f} m of ({:.1f}, {:.1f}, {:.1f}) m", r.radius_m, r.centre(0), r.centre(1), r.centre(2));
                // (A ball that already holds more than its share is left at weight 1.)
                status(r.weight > 1.0 ? fmt::format("focus: {:g} % of the starts within {} (density x {:.2f})", 100.0 * a->focus_share, ball, r.weight)
                                      : fmt::format("focus: more than {:g} % of the starts lie within {} already (density x 1)", 100.0 * a->focus_share, ball));
                options.regions.push_back(r);
              }
            }
            const bool show = !a->quiet && isatty(STDERR_FILENO) && mpi.rank() == 0;
            const auto start = std::chrono::steady_clock::now();
            std::int64_t first_done = -1;
            auto progress = [&](std::int64_t done, std::int64_t total) {
              if (first_done < 0) first_done = done;
              if (!show) return;
              const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
              const double rate = s > 0.0 ? static_cast<double>(done - first_done) / s : 0.0;
              std::fprintf(stderr, "\r%lld / %lld samples, %.0f hops/s, ETA %.0f s   ", static_cast<long long>(done),
                           static_cast<long long>(total), rate, rate > 0.0 ? static_cast<double>(total - done) / rate : 0.0);
              if (done == total) std::fputc('\n', stderr);
            };
            const auto attributes = rl::sample_attributes(*opened, a->body, sim);
            if (mpi.size() == 1) {
              rl::run_sampling(sim, body.data, grid, options, a->out, a->resume, attributes, progress);
            } else {
              // Ranks split the chunks; rank 0 clears a stale chunk folder first and merges last.
              try {
                if (mpi.rank() == 0 && !a->resume) std::filesystem::remove_all(a->out + ".parts");
                mpi.barrier();
                options.rank = mpi.rank();
                options.ranks = mpi.size();
                rl::run_sampling(sim, body.data, grid, options, a->out, true, attributes, mpi.rank() == 0 ? progress : rl::SampleProgress{});
                mpi.barrier();
                if (mpi.rank() != 0) return;
                options.rank = 0;
                options.ranks = 1;
                rl::run_sampling(sim, body.data, grid, options, a->out, true, attributes);
              } catch (const std::exception& e) {
                mpi.abort("rank " + std::to_string(mpi.rank()) + ": " + e.what());
              }
            }
            const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            std::snprintf(line, sizeof line, "wrote %s: %lld samples in %.1f s (%.0f hops/s)", a->out.c_str(), static_cast<long long>(a->n), s,
                          static_cast<double>(a->n - std::max<std::int64_t>(first_done, 0)) / s);
            status(line);
          }};
}

}  // namespace hopnav::app
