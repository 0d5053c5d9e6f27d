#include "cli.hpp"

#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/info.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <fmt/format.h>

#include "hopnav/core/error.hpp"
#include "hopnav/mesh/validate.hpp"

namespace hopnav::app {

void ThreadsOption::add_to(CLI::App& app) {
  app.add_option("--threads", threads, "Worker threads (default: all cores)")->check(CLI::NonNegativeNumber);
}

struct ThreadLimit::Impl {
  explicit Impl(int threads)
      : control(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads)) {}
  tbb::global_control control;
};

ThreadLimit::ThreadLimit(int threads) : impl_(threads > 0 ? std::make_unique<Impl>(threads) : nullptr) {}
ThreadLimit::~ThreadLimit() = default;

void UnitsOption::add_to(CLI::App& app) {
  app.add_option("--units", text,
                 "Length unit of the shape file: km, m or auto (km when the largest extent is below 200)")
      ->default_val("auto");
}

mesh::LoadOptions UnitsOption::load_options() const {
  mesh::LoadOptions options;
  options.units = mesh::parse_units(text);
  return options;
}

CLI::Option* FocusSitesOption::add_to(CLI::App& app, const std::string& help) {
  const std::vector<std::string> names = {rl::focus_sites_name(rl::FocusSites::starts_and_goals), rl::focus_sites_name(rl::FocusSites::starts)};
  return app.add_option("--focus-sites", text, help)->check(CLI::IsMember(names))->default_val(text);
}

CLI::Validator finite_number() {
  return CLI::Validator(
      [](std::string& text) {
        double x = 0.0;
        const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), x);
        if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(x)) return std::string("must be a finite number");
        return std::string();
      },
      "FINITE");
}

void require_output_folder(const std::string& path) {
  const std::filesystem::path folder = std::filesystem::absolute(path).parent_path();
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec)) throw InputError(path, "the output folder " + folder.string() + " does not exist");
}

void status(const std::string& line) {
  std::fputs(line.c_str(), stderr);
  std::fputc('\n', stderr);
}

Eigen::Vector3d parse_triple(const std::string& text, const std::string& option) {
  return parse_numbers(text, 3, option);
}

mesh::TriMesh load_body(const std::string& path, const UnitsOption& units) {
  mesh::LoadedMesh loaded = mesh::load_mesh(path, units.load_options());
  status(path + ": " + loaded.units.line());
  for (const auto& note : loaded.notes) status(path + ": " + note);
  mesh::ValidationOptions options;
  options.check_self_intersections = false;
  mesh::require_usable(mesh::validate_mesh(loaded.mesh, options), path);
  return std::move(loaded.mesh);
}

std::pair<double, double> parse_range(const std::string& text, const std::string& option) {
  const Eigen::VectorXd r = parse_numbers(text, 2, option);
  if (!(r(0) < r(1))) throw InputError(option, "needs lo < hi");
  return {r(0), r(1)};
}

Eigen::VectorXd parse_numbers(const std::string& text, int count, const std::string& option) {
  Eigen::VectorXd v(count);
  std::size_t pos = 0;
  for (int i = 0; i < count; ++i) {
    const std::size_t end = i < count - 1 ? text.find(',', pos) : text.size();
    if (end == std::string::npos || (i == count - 1 && text.find(',', pos) != std::string::npos)) {
      throw InputError(option, "expected " + std::to_string(count) + " comma-separated numbers, got '" + text + "'");
    }
    const std::string part = text.substr(pos, end - pos);
    double x = 0.0;
    const auto [ptr, ec] = std::from_chars(part.data(), part.data() + part.size(), x);
    if (ec != std::errc() || ptr != part.data() + part.size() || !std::isfinite(x)) {
      throw InputError(option, "'" + part + "' is not a finite number");
    }
    v(i) = x;
    pos = end + 1;
  }
  return v;
}

void PhysicsOptions::add_to(CLI::App& app) {
  app.add_option("--friction", friction, "Coulomb friction coefficient mu (default 0.6, an assumption: docs/physics.md)")
      ->check(CLI::Range(0.0, 10.0));
  app.add_option("--gm-sigma", gm_sigma, "1-sigma relative GM uncertainty, drawn per hop (default 0.07: Itokawa's density, Abe et al. 2006)")
      ->check(CLI::Range(0.0, 0.5));
  app.add_option("--physics", set, "Any hop parameter as KEY=VALUE, SI units (repeatable; keys in docs/physics.md)");
}

dynamics::HopOptions PhysicsOptions::apply(const dynamics::HopOptions& base) const {
  // Through the recorded form, so every key and value is checked exactly as a sample file's are:
  // the given values are appended to base's record, and parse_hop_options lets a later key win.
  const std::string record = ";" + dynamics::describe(base);
  std::string text = record.substr(1);
  auto override_with = [&](const std::string& key, const std::string& value) {
    if (record.find(";" + key + "=") == std::string::npos) throw InputError("--physics", "unknown key '" + key + "' (keys: docs/physics.md)");
    text += ";" + key + "=" + value;
  };
  if (friction >= 0.0) override_with("friction_coefficient", fmt::format("{:.17g}", friction));
  if (gm_sigma >= 0.0) override_with("gm_sigma_rel", fmt::format("{:.17g}", gm_sigma));
  for (const std::string& item : set) {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) throw InputError("--physics", "'" + item + "' is not KEY=VALUE");
    override_with(item.substr(0, eq), item.substr(eq + 1));
  }
  dynamics::HopOptions o = dynamics::parse_hop_options(text, "--physics");
  o.record_path = base.record_path;
  o.track_jacobi = base.track_jacobi;
  o.check_arcs = base.check_arcs;
  return o;
}

}  // namespace hopnav::app
