// hopnav render BODY: ray-traced pictures of fields, policies, sites and hops, and the reference
// work's figures (--figure convergence | hops | sites).

#include <fmt/format.h>

#include <memory>
#include <string>
#include <tuple>

#include "body_context.hpp"
#include "cli.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/raycast/scene.hpp"
#include "hopnav/rl/figures.hpp"
#include "hopnav/rl/value_maps.hpp"

namespace hopnav::app {
namespace {

struct RenderArgs {
  std::string body, field, policy, paths, sites, figure, out, view, size = "800x600", colormap = "viridis", range, light, hop;
  std::string iterations;
  double azimuth_deg = 45.0, elevation_deg = 25.0, distance = 1.05, fov_deg = 30.0;
  bool shadows = false;
  int runs = 20;
  std::uint64_t seed = 1;
  ThreadsOption threads;
};

Eigen::Vector2i parse_size(const std::string& text) {
  const auto x = text.find('x');
  int w = 0, h = 0;
  try {
    if (x == std::string::npos) throw std::invalid_argument("no x");
    std::size_t used = 0;
    w = std::stoi(text.substr(0, x), &used);
    if (used != x) throw std::invalid_argument("trailing");
    h = std::stoi(text.substr(x + 1), &used);
    if (used != text.size() - x - 1) throw std::invalid_argument("trailing");
  } catch (const std::exception&) {
    throw InputError("--size", "expected WIDTHxHEIGHT in pixels, e.g. 800x600");
  }
  if (w < 16 || h < 16 || w > 8192 || h > 8192) throw InputError("--size", "each side must be 16-8192 px");
  return {w, h};
}

std::vector<int> parse_iterations(const std::string& text) {
  std::vector<int> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    try {
      std::size_t used = 0;
      const std::string cell = text.substr(start, comma - start);
      out.push_back(std::stoi(cell, &used));
      if (used != cell.size() || out.back() < 0) throw std::invalid_argument("bad");
    } catch (const std::exception&) {
      throw InputError("--iterations", "expected comma-separated iteration numbers, e.g. 0,1,5,15");
    }
    start = comma + 1;
  }
  return out;
}

}  // namespace

Command add_render(CLI::App& root) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* app = root.add_subcommand("render", "Ray-traced PNG of a body: a field, sites, hop paths, or a reference figure");
  app->add_option("body", a->body, "Body file from hopnav preprocess")->required();
  app->add_option("--field", a->field, std::string("Colour by: ") + rl::display_field_keys() + " (default: value with a policy, else geopotential)");
  app->add_option("--policy", a->policy, "Policy file from hopnav train");
  app->add_option("--paths", a->paths, "Trajectories to overlay: CSV run,t,x,y,z from hopnav simulate --out");
  app->add_option("--sites", a->sites, "Scenario (FILE or FILE:NAME) whose goals (green), hazards (red) and start (white) are drawn");
  app->add_option("--figure", a->figure,
                  "convergence: value after --iterations (needs --policy); hops: --runs noisy hops from the scenario start with the policy's "
                  "action there or --hop (needs --sites); sites: geopotential with the scenario's sites (needs --sites)")
      ->check(CLI::IsMember({"convergence", "hops", "sites"}));
  app->add_option("--out", a->out, "Output PNG")->required();
  app->add_option("--view", a->view, "Named view: +x, -x, +y, -y, +z, -z, iso (overrides --azimuth/--elevation)")
      ->check(CLI::IsMember({"+x", "-x", "+y", "-y", "+z", "-z", "iso"}));
  app->add_option("--azimuth", a->azimuth_deg, "Camera azimuth [deg, from +x toward +y]")->check(finite_number())->default_val(45.0);
  app->add_option("--elevation", a->elevation_deg, "Camera elevation [deg above the xy plane]")->check(finite_number())->default_val(25.0)
      ->check(CLI::Range(-90.0, 90.0));
  app->add_option("--distance", a->distance, "Camera distance, in units of the distance at which the body fills the view")
      ->check(finite_number())->default_val(1.05)->check(CLI::Range(0.2, 100.0));
  app->add_option("--fov", a->fov_deg, "Vertical field of view [deg]")->check(finite_number())->default_val(30.0)->check(CLI::Range(1.0, 120.0));
  app->add_option("--size", a->size, "Image (per panel) WIDTHxHEIGHT [px]")->default_val("800x600");
  app->add_option("--colormap", a->colormap, "viridis or turbo")->default_val("viridis")->check(CLI::IsMember({"viridis", "turbo"}));
  app->add_option("--range", a->range, "Colour range lo,hi in the field's display unit");
  app->add_option("--light", a->light, "Directional light from azimuth,elevation [deg] (default: a headlight from the camera)");
  app->add_flag("--shadows", a->shadows, "Cast shadows from the --light");
  app->add_option("--iterations", a->iterations, "Iterations for --figure convergence, e.g. 0,1,5,15 (default: every snapshot the policy file holds)");
  app->add_option("--hop", a->hop, "For --figure hops: heading psi [deg], speed [m/s] (default: the policy's action at the start)");
  app->add_option("--runs", a->runs, "For --figure hops: number of noisy hops")->default_val(20)->check(CLI::Range(1, 1000));
  app->add_option("--seed", a->seed, "For --figure hops: seed of the hop noise")->default_val(1);
  a->threads.add_to(*app);
  return {app, [a, app] {
            if (core::lower_extension(a->out) != "png") throw InputError(a->out, "renders are written as .png");
            require_output_folder(a->out);
            if ((a->figure == "hops" || a->figure == "sites") && a->sites.empty()) throw InputError("--sites", "--figure " + a->figure + " needs a scenario");
            if (a->figure == "convergence" && a->policy.empty()) throw InputError("--policy", "--figure convergence needs a policy file");
            if (a->figure == "hops" && a->policy.empty() && a->hop.empty()) throw InputError("--hop", "--figure hops needs --policy or --hop");
            if (a->shadows && a->light.empty()) throw InputError("--shadows", "shadows need a --light direction");
            ThreadLimit limit(a->threads.threads);
            rl::ViewOptions view;
            const Eigen::Vector2i size = parse_size(a->size);
            view.width = size.x();
            view.height = size.y();
            view.azimuth_deg = a->azimuth_deg;
            view.elevation_deg = a->elevation_deg;
            if (!a->view.empty()) viz::named_view(a->view, view.azimuth_deg, view.elevation_deg);
            view.distance_factor = a->distance;
            view.vertical_fov_deg = a->fov_deg;
            view.shadows = a->shadows;
            view.colormap = *viz::parse_colormap(a->colormap);
            if (!a->light.empty()) {
              const Eigen::VectorXd l = parse_numbers(a->light, 2, "--light");
              const double az = l(0) * std::numbers::pi / 180.0, el = l(1) * std::numbers::pi / 180.0;
              view.light_direction = Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
            }
            // Figures about sites look at them unless the user placed the camera.
            const bool camera_given = !a->view.empty() || app->count("--azimuth") > 0 || app->count("--elevation") > 0;
            const auto body = surface_features::Body::open(a->body);
            const surface_features::SurfaceData& data = body->data();
            std::unique_ptr<rl::PolicyFile> policy;
            if (!a->policy.empty()) {
              policy = std::make_unique<rl::PolicyFile>(rl::load_policy_file(a->policy));
              rl::check_policy_body(*policy, a->policy, body->file(), a->body);
            }
            std::unique_ptr<rl::Scenario> scenario;
            if (!a->sites.empty()) {
              scenario = std::make_unique<rl::Scenario>(rl::load_scenario(a->sites));
              rl::check_scenario_body(*scenario, body->parameters().source_file);
            }
            const raycast::Scene& scene = *body->scene();
            std::shared_ptr<const surface_features::FeatureMap> features;
            if (policy) features = rl::policy_feature_map(*policy, a->policy, body);
            Eigen::Vector3d centre;
            double radius = 0.0;
            rl::bounding_sphere(data.mesh, centre, radius);
            const std::vector<viz::SurfaceRing> rings = scenario ? rl::scenario_rings(*scenario, radius) : std::vector<viz::SurfaceRing>{};
            const mesh::VertexFieldTable fields = rl::vertex_fields(data, features.get(), policy.get());
            viz::Image image;
            if (a->figure == "convergence") {
              // A run that converged early holds fewer snapshots than 0,1,5,15: by default, show those it has.
              const std::vector<int> iterations = a->iterations.empty() ? policy->snapshot_iterations : parse_iterations(a->iterations);
              image = rl::convergence_figure(scene, *features, *policy, iterations, rings, view);
            } else {
              std::vector<Points3> paths;
              if (!a->paths.empty()) paths = rl::load_paths_csv(a->paths);
              std::string title;
              if (a->figure == "sites") {
                title = "scenario " + scenario->name + ": goal (green), " + (scenario->hazards.empty() ? "" : "hazard (red), ") + "start (white)";
              }
              std::string key = !a->field.empty() ? a->field : policy && a->figure.empty() ? "value" : "geopotential";
              if (a->figure == "hops") {
                // The physics the policy's samples were flown with (the defaults without a policy).
                dynamics::HopOptions options = policy ? dynamics::parse_hop_options(policy->hop_physics, a->policy) : dynamics::HopOptions{};
                options.record_path = true;
                const auto sim = simulator_of(*body, options);
                const dynamics::RestPoint start = sim->rest_point_near(scenario->start);
                double psi = 0.0, speed = 0.0;
                if (!a->hop.empty()) {
                  const Eigen::VectorXd h = parse_numbers(a->hop, 2, "--hop");
                  psi = h(0);
                  speed = h(1);
                  if (!(speed >= 0.0)) throw InputError("--hop", "speed must be non-negative");
                } else {
                  Eigen::VectorXd value;
                  Eigen::VectorXi best;
                  Points3 s(1, 3);
                  s.row(0) = start.surface.transpose();
                  rl::greedy(features->evaluate(s), policy->theta, value, best);
                  psi = policy->grid.psi_deg(best(0));
                  speed = policy->grid.speed_m_s(best(0));
                }
                const std::vector<dynamics::HopResult> results = dynamics::hop_many(*sim, start, psi, speed, a->seed, static_cast<std::size_t>(a->runs));
                for (const auto& r : results) paths.push_back(r.path.rightCols<3>());
                if (!camera_given) rl::view_toward(start.surface, centre, view.azimuth_deg, view.elevation_deg);
                title = fmt::format("{} hops, psi {:.0f} deg, {:.1f} cm/s", a->runs, psi, 100.0 * speed);
                status(fmt::format("{} noisy hops from the start of {} (facet {}), psi {:.1f} deg, speed {:.4f} m/s", a->runs, scenario->name,
                                   start.facet, psi, speed));
              }
              if (a->figure == "sites" && !camera_given) {
                Eigen::Vector3d mean = scenario->start;
                for (const auto& s : scenario->sites()) mean += s.centre;
                rl::view_toward(mean / (1.0 + static_cast<double>(scenario->sites().size())), centre, view.azimuth_deg, view.elevation_deg);
              }
              rl::DisplayField field = rl::display_field(fields, key, policy.get());
              if (!a->range.empty()) std::tie(field.range.lo, field.range.hi) = parse_range(a->range, "--range");
              image = rl::panels_figure(scene, {field}, {title}, rings, paths, view);
            }
            viz::write_png(image, a->out);
            status(fmt::format("wrote {} ({}x{} px; camera azimuth {:.1f} deg, elevation {:.1f} deg)", a->out, image.width, image.height,
                               view.azimuth_deg, view.elevation_deg));
          }};
}

}  // namespace hopnav::app
