// hopnav simulate SHAPE: N noisy hops from one resting point (the reference work's Fig. 4).

#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli.hpp"
#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/surface_features/body.hpp"
#include "hopnav/dynamics/hop.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/raycast/scene.hpp"

namespace hopnav::app {
namespace {

struct SimulateArgs {
  std::string shape, from, hop, out, summary, field = "exact";
  UnitsOption units;
  ThreadsOption threads;
  PhysicsOptions physics;
  double density = 0.0, G = dynamics::kGravitationalConstant, period_hours = 0.0;
  double elevation_deg = 45.0, max_hours = 8.0;
  int runs = 20;
  std::uint64_t seed = 1;
};

/// Paths as CSV rows run,t,x,y,z.
std::string paths_csv(const std::vector<dynamics::HopResult>& results) {
  std::string s = "run,t,x,y,z\n";
  char line[160];
  for (std::size_t run = 0; run < results.size(); ++run) {
    const auto& p = results[run].path;
    for (Eigen::Index k = 0; k < p.rows(); ++k) {
      std::snprintf(line, sizeof line, "%zu,%.17g,%.17g,%.17g,%.17g\n", run, p(k, 0), p(k, 1), p(k, 2), p(k, 3));
      s += line;
    }
  }
  return s;
}

/// Paths as a PLY polyline set: vertices (x, y, z, t, run) and one edge per consecutive pair of a
/// run. Written by hand because assimp's PLY exporter has no edge element.
std::string paths_ply(const std::vector<dynamics::HopResult>& results) {
  Eigen::Index vertices = 0, edges = 0;
  for (const auto& r : results) {
    vertices += r.path.rows();
    edges += std::max<Eigen::Index>(r.path.rows() - 1, 0);
  }
  std::string s = "ply\nformat ascii 1.0\ncomment hopnav simulate: hop paths, body frame, metres and seconds\n";
  s += "element vertex " + std::to_string(vertices) +
       "\nproperty double x\nproperty double y\nproperty double z\nproperty double t\nproperty int run\n";
  s += "element edge " + std::to_string(edges) + "\nproperty int vertex1\nproperty int vertex2\nend_header\n";
  char line[160];
  for (std::size_t run = 0; run < results.size(); ++run) {
    const auto& p = results[run].path;
    for (Eigen::Index k = 0; k < p.rows(); ++k) {
      std::snprintf(line, sizeof line, "%.17g %.17g %.17g %.17g %zu\n", p(k, 1), p(k, 2), p(k, 3), p(k, 0), run);
      s += line;
    }
  }
  Eigen::Index base = 0;
  for (const auto& r : results) {
    for (Eigen::Index k = 1; k < r.path.rows(); ++k) s += std::to_string(base + k - 1) + " " + std::to_string(base + k) + "\n";
    base += r.path.rows();
  }
  return s;
}

std::string summary_csv(const std::vector<dynamics::HopResult>& results) {
  std::string s = "run,outcome,rest_x,rest_y,rest_z,rest_facet,time_s,bounces,slide_m,gm_scale\n";
  char line[256];
  for (std::size_t run = 0; run < results.size(); ++run) {
    const auto& r = results[run];
    std::snprintf(line, sizeof line, "%zu,%s,%.17g,%.17g,%.17g,%d,%.17g,%d,%.17g,%.17g\n", run, dynamics::to_string(r.outcome),
                  r.rest.surface(0), r.rest.surface(1), r.rest.surface(2), r.rest.facet, r.time_s, r.bounces, r.slide_m, r.gm_scale);
    s += line;
  }
  return s;
}

}  // namespace

Command add_simulate(CLI::App& root) {
  auto a = std::make_shared<SimulateArgs>();
  CLI::App* app = root.add_subcommand("simulate", "Simulate noisy hops from one resting point: flight, bounces, rest");
  app->add_option("shape", a->shape, "Shape model (a closed, outward body): gravity and contact mesh")->required();
  app->add_option("--density", a->density, "Bulk density [kg/m^3]")->check(finite_number())->required()->check(CLI::PositiveNumber);
  app->add_option("--G", a->G, "Gravitational constant [m^3 kg^-1 s^-2]")->check(finite_number())->default_val(dynamics::kGravitationalConstant)
      ->check(CLI::PositiveNumber);
  app->add_option("--period-hours", a->period_hours, "Rotation period about +z [h] (0: not rotating)")->check(finite_number())->required()
      ->check(CLI::NonNegativeNumber);
  app->add_option("--from", a->from, "Start x,y,z [m, body frame], any point near the surface (snapped to it)")->required();
  app->add_option("--hop", a->hop, "Commanded heading psi [deg, from the projected spin axis toward n x e1], speed [m/s]")
      ->required();
  app->add_option("--runs", a->runs, "Number of noisy hops")->default_val(20)->check(CLI::Range(1, 100000000));
  app->add_option("--seed", a->seed, "Seed: run k is a pure function of (seed, k)")->default_val(1);
  app->add_option("--elevation-deg", a->elevation_deg, "Launch elevation from the local normal [deg]")->check(finite_number())->default_val(45.0)
      ->check(CLI::Range(0.0, 89.0));
  app->add_option("--max-hours", a->max_hours, "Timeout of one hop [h]")->check(finite_number())->default_val(8.0)->check(CLI::PositiveNumber);
  app->add_option("--field", a->field, "Gravity: exact (Werner-Scheeres at every step) or cached (tables built first)")
      ->default_val("exact")->check(CLI::IsMember({"exact", "cached"}));
  app->add_option("--out", a->out, "Sampled paths: .csv (run,t,x,y,z) or .ply (vertices with t and run, edges)");
  app->add_option("--summary", a->summary, "CSV, one row per run: run,outcome,rest_x,rest_y,rest_z,rest_facet,time_s,bounces,slide_m,gm_scale");
  a->units.add_to(*app);
  a->threads.add_to(*app);
  a->physics.add_to(*app);
  return {app, [a] {
            if (a->out.empty() && a->summary.empty()) throw InputError("--summary", "give --summary and/or --out");
            if (!a->out.empty() && core::lower_extension(a->out) != "csv" && core::lower_extension(a->out) != "ply") {
              throw InputError(a->out, "paths are written as .csv or .ply");
            }
            if (!a->out.empty()) require_output_folder(a->out);
            if (!a->summary.empty()) require_output_folder(a->summary);
            ThreadLimit limit(a->threads.threads);
            const Eigen::Vector3d from = parse_triple(a->from, "--from");
            const Eigen::VectorXd action = parse_numbers(a->hop, 2, "--hop");
            if (!(action(1) >= 0.0)) throw InputError("--hop", "speed must be non-negative");
            status("--from in metres (body frame); --hop heading in degrees, speed in m/s; --period-hours in hours");
            surface_features::BodyParameters physics;
            physics.density_kg_m3 = a->density;
            physics.G = a->G;
            physics.period_s = a->period_hours * 3600.0;  // about +z
            std::shared_ptr<const surface_features::Body> body = surface_features::Body::from_shape(load_body(a->shape, a->units), physics);
            // Checked before any long set-up.
            const double gap = body->scene()->closest_point(from)->distance;
            const mesh::Box3 box = mesh::bounding_box(body->mesh().vertices);
            if (gap > 0.05 * (box.max - box.min).norm()) {
              throw InputError("--from", "the point is " + fmt::format("{:.3g}", gap) + " m from the surface (more than 5% of the body's size)");
            }
            if (a->field == "cached") {
              status("building the cached field ...");
              dynamics::CachedFieldOptions co;
              co.outer_radius_m = -1.0;  // tables out to the escape radius
              body = body->with_cached_field(co);
              status("cached field built in " + fmt::format("{:.1f}", body->cached_field()->stats().build_seconds) + " s");
            }
            dynamics::HopOptions options;
            options.elevation_deg = a->elevation_deg;
            options.max_time_s = a->max_hours * 3600.0;
            options.record_path = !a->out.empty();
            options = a->physics.apply(options);
            const auto sim = body->simulator(options);
            const dynamics::RestPoint start = sim->rest_point_near(from);
            status("start snapped " + fmt::format("{:.3g}", std::abs(gap)) + " m onto facet " + std::to_string(start.facet) + " at " +
                   fmt::format("{:.3f}", start.surface(0)) + "," + fmt::format("{:.3f}", start.surface(1)) + "," + fmt::format("{:.3f}", start.surface(2)) + " m");
            const std::vector<dynamics::HopResult> results =
                dynamics::hop_many(*sim, start, action(0), action(1), a->seed, static_cast<std::size_t>(a->runs));
            int counts[4] = {0, 0, 0, 0};
            double time = 0.0, slide = 0.0;
            for (const auto& r : results) {
              ++counts[static_cast<int>(r.outcome)];
              time += r.time_s;
              slide += r.slide_m;
            }
            if (!a->summary.empty()) core::write_file_atomically(a->summary, summary_csv(results));
            if (!a->out.empty()) {
              core::write_file_atomically(a->out, core::lower_extension(a->out) == "csv" ? paths_csv(results) : paths_ply(results));
            }
            status(fmt::format("{} hops: {} settled, {} escaped, {} timed out, {} at the bounce cap; mean time {:.1f} s, mean slide {:.3g} m",
                               a->runs, counts[0], counts[1], counts[2], counts[3], time / a->runs, slide / a->runs));
          }};
}

}  // namespace hopnav::app
