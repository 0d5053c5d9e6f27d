// hopnav gravity SHAPE: the exact polyhedral field at given points, or a summary of the body's.
#include <Eigen/Core>
#include <cstdio>
#include <numbers>
#include <sstream>

#include <fmt/format.h>

#include "cli.hpp"
#include "hopnav/dynamics/gravity_mesh.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/dynamics/rotation.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/mesh/remesh.hpp"

namespace hopnav::app {
namespace {

struct GravityArgs {
  std::string shape, points, out;
  UnitsOption units;
  ThreadsOption threads;
  double density = 0.0;
  double G = dynamics::kGravitationalConstant;
  double period_hours = 0.0;
  std::int64_t gravity_faces = 0;
};

std::string fmt6(double x) { return fmt::format("{:.6g}", x); }

}  // namespace

Command add_gravity(CLI::App& root) {
  auto a = std::make_shared<GravityArgs>();
  CLI::App* app = root.add_subcommand("gravity", "Exact constant-density polyhedral gravity (Werner-Scheeres) of a shape model");
  app->add_option("shape", a->shape, "Shape model (a closed, outward body)")->required();
  app->add_option("--density", a->density, "Bulk density [kg/m^3]")->check(finite_number())->required()->check(CLI::PositiveNumber);
  app->add_option("--G", a->G, "Gravitational constant [m^3 kg^-1 s^-2]")->check(finite_number())->default_val(dynamics::kGravitationalConstant)
      ->check(CLI::PositiveNumber);
  app->add_option("--points", a->points, "CSV of field points with header x,y,z [m, body frame]");
  app->add_option("--out", a->out, "CSV written with x,y,z,U,gx,gy,gz,laplacian (SI, %.17g); needs --points");
  app->add_option("--period-hours", a->period_hours, "Rotation period [h] for the effective-gravity summary (0: none)")
      ->check(CLI::NonNegativeNumber);
  app->add_option("--gravity-faces", a->gravity_faces,
                  "Use a simplified copy with about N faces as the gravity mesh and report the error it costs")
      ->check(CLI::PositiveNumber);
  a->units.add_to(*app);
  a->threads.add_to(*app);
  return {app, [a] {
            if (!a->points.empty() && a->out.empty()) throw InputError("--out", "is required with --points");
            if (a->points.empty() && !a->out.empty()) throw InputError("--points", "is required with --out");
            ThreadLimit limit(a->threads.threads);
            const mesh::TriMesh body = load_body(a->shape, a->units);
            mesh::TriMesh gravity_mesh = body;
            std::unique_ptr<dynamics::PolyhedralGravity> full;
            if (a->gravity_faces > 0 && a->gravity_faces < body.num_faces()) {
              try {
                gravity_mesh = mesh::simplify_mesh(body, a->gravity_faces);
              } catch (const InputError& e) {
                throw InputError("--gravity-faces", e.problem());
              }
              full = std::make_unique<dynamics::PolyhedralGravity>(body, a->density, a->G);
            }
            const dynamics::PolyhedralGravity g(gravity_mesh, a->density, a->G);
            status("density " + fmt6(a->density) + " kg/m^3, G " + fmt6(a->G) + " m^3 kg^-1 s^-2, gravity mesh " +
                   std::to_string(gravity_mesh.num_faces()) + " faces, kernel " + dynamics::PolyhedralGravity::kernel_name());
            if (full) {
              const dynamics::GravityMeshError e = dynamics::compare_gravity_models(*full, g, body, 1.0);
              status("gravity mesh " + std::to_string(gravity_mesh.num_faces()) + " faces vs full " + std::to_string(body.num_faces()) +
                     " at " + std::to_string(e.points) + " points 1 m above the surface: max relative error " + fmt6(e.max_relative) +
                     ", rms " + fmt6(e.rms_relative) + ", max angle " + fmt6(e.max_angle_deg) + " deg");
            }
            if (!a->points.empty()) {
              const auto points = core::read_points_csv(a->points);
              status(a->points + ": " + std::to_string(points.rows()) + " points (metres, body frame)");
              Eigen::VectorXd u, laplacian;
              Points3 acc;
              g.evaluate_batch(points, u, acc, &laplacian);
              Eigen::MatrixXd rows(points.rows(), 8);
              rows.leftCols(3) = points;
              rows.col(3) = u;
              rows.block(0, 4, points.rows(), 3) = acc;
              rows.col(7) = laplacian;
              core::write_csv(a->out, "x,y,z,U,gx,gy,gz,laplacian", rows);
              status("wrote " + a->out);
              return;
            }
            // Summary: mass and |g| over the face centroids (on the surface).
            Points3 centroids(body.num_faces(), 3);
            for (Eigen::Index f = 0; f < body.num_faces(); ++f) {
              centroids.row(f) = mesh::face_centroid(body, f).transpose();
            }
            Eigen::VectorXd u;
            Points3 acc;
            g.evaluate_batch(centroids, u, acc);
            const dynamics::Rotation spin = dynamics::Rotation::from_period(a->period_hours * 3600.0);
            Eigen::VectorXd mag(acc.rows()), eff(acc.rows());
            for (Eigen::Index i = 0; i < acc.rows(); ++i) {
              mag(i) = acc.row(i).norm();
              const Eigen::Vector3d r = centroids.row(i).transpose();
              eff(i) = (acc.row(i).transpose() - spin.omega.cross(spin.omega.cross(r))).norm();
            }
            std::ostringstream s;
            s << "volume               " << fmt6(g.volume()) << " m^3\n"
              << "mass                 " << fmt6(g.mass()) << " kg\n"
              << "GM                   " << fmt6(g.gm()) << " m^3/s^2\n"
              << "centre of mass       " << fmt6(g.centroid()(0)) << " " << fmt6(g.centroid()(1)) << " " << fmt6(g.centroid()(2)) << " m\n"
              << "surface |g|          " << fmt6(mag.minCoeff()) << " .. " << fmt6(mag.maxCoeff()) << " m/s^2 (mean " << fmt6(mag.mean())
              << ", at " << acc.rows() << " face centroids)\n";
            if (a->period_hours > 0.0) {
              s << "surface |g_eff|      " << fmt6(eff.minCoeff()) << " .. " << fmt6(eff.maxCoeff()) << " m/s^2 (rotation "
                << fmt6(a->period_hours) << " h about +z)\n";
            }
            std::fputs(s.str().c_str(), stdout);
          }};
}

}  // namespace hopnav::app
