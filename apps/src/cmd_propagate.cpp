// hopnav propagate SHAPE: free flight in the rotating body frame (no contact).
#include <cstdio>

#include "cli.hpp"
#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/dynamics/propagate.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"

namespace hopnav::app {
namespace {

struct PropagateArgs {
  std::string shape, state, out;
  UnitsOption units;
  ThreadsOption threads;
  double density = 0.0, G = dynamics::kGravitationalConstant, period_hours = 0.0;
  double duration = 0.0, dt_out = 0.0, rtol = 1e-10, atol = 1e-9;
  bool exact = false, cached = false;
};

}  // namespace

Command add_propagate(CLI::App& root) {
  auto a = std::make_shared<PropagateArgs>();
  CLI::App* app = root.add_subcommand("propagate", "Propagate a free-flight trajectory in the rotating body frame (no contact)");
  app->add_option("shape", a->shape, "Shape model (a closed, outward body)")->required();
  app->add_option("--density", a->density, "Bulk density [kg/m^3]")->check(finite_number())->required()->check(CLI::PositiveNumber);
  app->add_option("--G", a->G, "Gravitational constant [m^3 kg^-1 s^-2]")->check(finite_number())->default_val(dynamics::kGravitationalConstant)
      ->check(CLI::PositiveNumber);
  app->add_option("--period-hours", a->period_hours, "Rotation period about +z [h] (0: not rotating)")->check(finite_number())->default_val(0.0)
      ->check(CLI::NonNegativeNumber);
  app->add_option("--state", a->state, "Initial x,y,z [m],vx,vy,vz [m/s] in the rotating body frame")->required();
  app->add_option("--duration", a->duration, "Duration [s]")->check(finite_number())->required()->check(CLI::PositiveNumber);
  app->add_option("--dt-out", a->dt_out, "Output interval [s]")->check(finite_number())->required()->check(CLI::PositiveNumber);
  app->add_option("--out", a->out, "CSV written with t,x,y,z,vx,vy,vz (SI, %.17g)")->required();
  app->add_option("--rtol", a->rtol, "Integrator relative tolerance")->check(finite_number())->default_val(1e-10)->check(CLI::PositiveNumber);
  app->add_option("--atol", a->atol, "Integrator absolute tolerance [m, m/s]")->check(finite_number())->default_val(1e-9)->check(CLI::PositiveNumber);
  auto* exact = app->add_flag("--exact", a->exact, "Exact polyhedral gravity at every step (default)");
  app->add_flag("--cached", a->cached, "Build the cached field first and propagate with it")->excludes(exact);
  a->units.add_to(*app);
  a->threads.add_to(*app);
  return {app, [a] {
            ThreadLimit limit(a->threads.threads);
            const Eigen::VectorXd s = parse_numbers(a->state, 6, "--state");
            dynamics::State y0;
            y0 << s(0), s(1), s(2), s(3), s(4), s(5);
            status("state in metres and m/s, rotating body frame; duration and output interval in seconds");
            const mesh::TriMesh body = load_body(a->shape, a->units);
            const dynamics::PolyhedralGravity exact_field(body, a->density, a->G);
            std::unique_ptr<dynamics::CachedField> cached;
            const dynamics::GravityField* field = &exact_field;
            if (a->cached) {
              status("building the cached field ...");
              cached = std::make_unique<dynamics::CachedField>(exact_field);
              const auto& st = cached->stats();
              status("cached field: " + std::to_string(st.nodes) + " nodes, " + std::to_string(st.fitted_cells) + " fitted cells, " +
                     std::to_string(st.bytes / 1000000) + " MB, " + std::to_string(st.build_seconds) + " s");
              field = cached.get();
            }
            if (exact_field.inside(y0.head<3>())) throw InputError("--state", "the initial position is inside the body");
            const dynamics::Rotation spin = dynamics::Rotation::from_period(a->period_hours * 3600.0);
            dynamics::IntegratorOptions options;
            options.relative_tolerance = a->rtol;
            options.absolute_tolerance = a->atol;
            dynamics::PropagationStats stats;
            const dynamics::TrajectoryRows path = dynamics::propagate(*field, spin, y0, a->duration, a->dt_out, options, &stats);
            core::write_csv(a->out, "t,x,y,z,vx,vy,vz", path);
            const Eigen::Index last = path.rows() - 1;
            const Eigen::Vector3d r(path(last, 1), path(last, 2), path(last, 3)), v(path(last, 4), path(last, 5), path(last, 6));
            const double j0 = spin.jacobi(y0.head<3>(), y0.tail<3>(), field->potential(y0.head<3>()));
            const double j1 = spin.jacobi(r, v, field->potential(r));
            char line[256];
            std::snprintf(line, sizeof line, "wrote %s: %lld rows; %ld steps (%ld rejected), %ld field evaluations; Jacobi drift %.3g (relative)",
                          a->out.c_str(), static_cast<long long>(path.rows()), stats.accepted_steps, stats.rejected_steps,
                          stats.field_evaluations, std::abs(j1 - j0) / std::abs(j0));
            status(line);
          }};
}

}  // namespace hopnav::app
