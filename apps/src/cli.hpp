#pragma once
// Shared pieces of the hopnav command line: options every command has, messages, exit codes.
#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "hopnav/dynamics/hop.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/rl/hop_dataset.hpp"

namespace hopnav::app {

/// Exit codes: 0 ok, 1 bad input or usage, 2 internal failure.
enum ExitCode : int { kOk = 0, kBadInput = 1, kInternal = 2 };

/// A subcommand: its CLI11 node and what to run when it was chosen.
struct Command {
  CLI::App* app = nullptr;
  std::function<void()> run;
};

/// --threads N (default: all cores); apply_threads() limits TBB for the rest of the run.
struct ThreadsOption {
  int threads = 0;
  void add_to(CLI::App& app);
};

/// The hop physics a command flies: --friction, --gm-sigma and --physics KEY=VALUE for any key of
/// dynamics::describe (docs/physics.md lists them with units and sources).
struct PhysicsOptions {
  double friction = -1.0;
  double gm_sigma = -1.0;
  std::vector<std::string> set;
  void add_to(CLI::App& app);
  [[nodiscard]] bool given() const { return friction >= 0.0 || gm_sigma >= 0.0 || !set.empty(); }
  /// `base` with every option given applied (InputError naming the option when a key or value is bad).
  [[nodiscard]] dynamics::HopOptions apply(const dynamics::HopOptions& base) const;
};

/// Keeps the TBB limit alive while a command runs.
class ThreadLimit {
 public:
  explicit ThreadLimit(int threads);
  ~ThreadLimit();
  ThreadLimit(const ThreadLimit&) = delete;
  ThreadLimit& operator=(const ThreadLimit&) = delete;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// --units km|m|auto, parsed into mesh::LoadOptions.
struct UnitsOption {
  std::string text = "auto";
  void add_to(CLI::App& app);
  [[nodiscard]] mesh::LoadOptions load_options() const;
};

/// --focus-sites starts+goals|starts (rl::FocusSites), shared by sample and demo.
struct FocusSitesOption {
  std::string text = rl::focus_sites_name(rl::FocusSites::starts_and_goals);
  CLI::Option* add_to(CLI::App& app, const std::string& help);
  [[nodiscard]] rl::FocusSites sites() const { return rl::parse_focus_sites(text); }
};

/// A CLI11 check that a value is a finite number: CLI11's own numeric checks let "nan" through.
CLI::Validator finite_number();

/// Throws InputError(path) unless the folder the output would be written into exists, so that a
/// long run never fails only at its end.
void require_output_folder(const std::string& path);

/// Status lines go to stderr (stdout carries results, e.g. JSON).
void status(const std::string& line);

/// Parses "a,b,c" into three finite numbers; throws InputError(option, ...) otherwise.
Eigen::Vector3d parse_triple(const std::string& text, const std::string& option);
/// Parses exactly `count` comma-separated finite numbers.
Eigen::VectorXd parse_numbers(const std::string& text, int count, const std::string& option);
/// Parses "lo,hi" with lo < hi.
std::pair<double, double> parse_range(const std::string& text, const std::string& option);

/// Loads a shape model (printing the unit assumed and the loader's notes) and requires it to be a
/// sound body: closed, manifold, outward, one component (else an InputError that suggests repair).
mesh::TriMesh load_body(const std::string& path, const UnitsOption& units);

Command add_info(CLI::App& root);
Command add_convert(CLI::App& root);
Command add_generate(CLI::App& root);
Command add_gravity(CLI::App& root);
Command add_propagate(CLI::App& root);
Command add_simulate(CLI::App& root);
Command add_preprocess(CLI::App& root);
Command add_sample(CLI::App& root);
Command add_train(CLI::App& root);
Command add_evaluate(CLI::App& root);
Command add_export(CLI::App& root);
Command add_render(CLI::App& root);
Command add_demo(CLI::App& root);

}  // namespace hopnav::app
