// hopnav preprocess SHAPE: everything later stages need about one body, in one HDF5 file.
#include <chrono>
#include <cstdio>
#include <optional>

#include <fmt/format.h>

#include "cli.hpp"
#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/dynamics/gravity_mesh.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/mesh/error.hpp"
#include "hopnav/mesh/file_io.hpp"
#include "hopnav/mesh/remesh.hpp"
#include "hopnav/mesh/repair.hpp"
#include "hopnav/mesh/validate.hpp"
#include "hopnav/surface_features/body_file.hpp"

namespace hopnav::app {
namespace {

struct PreprocessArgs {
  std::string shape, out;
  UnitsOption units;
  ThreadsOption threads;
  double density = 0.0, G = dynamics::kGravitationalConstant, period_hours = 0.0;
  int eigenfunctions = 64;
  bool repair = false, no_cached_field = false;
  double field_cell_m = -1.0;
  std::int64_t gravity_faces = 0;
};

std::string seconds(double s) { return fmt::format("{:.1f} s", s); }

/// The simplified gravity mesh --gravity-faces asks for (none when it is absent or not below the
/// shape's face count), with its measured cost; records its digest in `p`.
std::optional<surface_features::GravityMesh> gravity_mesh(const mesh::TriMesh& body, const PreprocessArgs& a,
                                                          surface_features::BodyParameters& p, surface_features::StageTimings& timings) {
  if (a.gravity_faces <= 0) return std::nullopt;
  if (a.gravity_faces >= body.num_faces()) {
    status(fmt::format("      --gravity-faces {} is not below the shape's {} faces: the shape is the gravity mesh", a.gravity_faces,
                       body.num_faces()));
    return std::nullopt;
  }
  const auto start = std::chrono::steady_clock::now();
  surface_features::GravityMesh g;
  const dynamics::PolyhedralGravity full(body, a.density, a.G);
  try {
    g.mesh = mesh::simplify_mesh(body, a.gravity_faces);
    const dynamics::PolyhedralGravity coarse(g.mesh, a.density, a.G);
    g.error = dynamics::compare_gravity_models(full, coarse, body, 1.0);
  } catch (const InputError& e) {
    throw InputError("--gravity-faces", "the simplified gravity mesh: " + e.problem());
  }
  p.gravity_digest = mesh::mesh_digest(g.mesh);
  p.gravity_faces = g.mesh.num_faces();
  timings["gravity_mesh"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  status(fmt::format("      gravity mesh {} faces (contact {}): at {} points 1 m above the surface max relative g error {:.2e}, "
                     "rms {:.2e}, max angle {:.3f} deg, {}",
                     g.mesh.num_faces(), body.num_faces(), g.error.points, g.error.max_relative, g.error.rms_relative,
                     g.error.max_angle_deg, seconds(timings["gravity_mesh"])));
  return g;
}

}  // namespace

Command add_preprocess(CLI::App& root) {
  auto a = std::make_shared<PreprocessArgs>();
  CLI::App* app = root.add_subcommand("preprocess", "Prepare a body file: gravity tables, slope, roughness, spectral basis");
  app->add_option("shape", a->shape, "Shape model (a closed, outward body; see --repair)")->required();
  app->add_option("--density", a->density, "Bulk density [kg/m^3]")->check(finite_number())->required()->check(CLI::PositiveNumber);
  app->add_option("--G", a->G, "Gravitational constant [m^3 kg^-1 s^-2]")->check(finite_number())->default_val(dynamics::kGravitationalConstant)
      ->check(CLI::PositiveNumber);
  app->add_option("--period-hours", a->period_hours, "Rotation period about +z [h] (0: not rotating)")->check(finite_number())->required()
      ->check(CLI::NonNegativeNumber);
  app->add_option("--eigenfunctions", a->eigenfunctions, "Laplace-Beltrami eigenfunctions to store")->default_val(64)
      ->check(CLI::Range(2, 2000));
  app->add_flag("--repair", a->repair, "Repair the shape first (weld, stitch, fill small holes, orient outward)");
  app->add_option("--field-cell-m", a->field_cell_m,
                  "Edge of the cached field's cells next to the surface [m] (default: volume-equivalent radius / 40, "
                  "max relative g error 1e-3; larger is faster to build and less accurate)")
      ->check(finite_number())->check(CLI::PositiveNumber);
  app->add_option("--gravity-faces", a->gravity_faces,
                  "Build gravity from a copy of the shape simplified to about N faces (quadric edge collapse; contact stays "
                  "on the full shape; the error it costs is measured 1 m above the surface and stored); default: the shape itself")
      ->check(CLI::PositiveNumber);
  app->add_flag("--no-cached-field", a->no_cached_field, "Skip the cached gravity tables (later stages then use the exact model)");
  app->add_option("--out", a->out, "Body file to write (HDF5, layout in docs/formats.md)")->required();
  a->units.add_to(*app);
  a->threads.add_to(*app);
  return {app, [a] {
            require_output_folder(a->out);
            ThreadLimit limit(a->threads.threads);
            const auto start = std::chrono::steady_clock::now();
            auto since = [](std::chrono::steady_clock::time_point t) {
              return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
            };
            surface_features::StageTimings timings;
            status("[1/6] load" + std::string(a->repair ? " and repair" : ""));
            mesh::LoadedMesh loaded = mesh::load_mesh(a->shape, a->units.load_options());
            status(a->shape + ": " + loaded.units.line());
            for (const auto& note : loaded.notes) status(a->shape + ": " + note);
            mesh::TriMesh body = std::move(loaded.mesh);
            if (a->repair) {
              mesh::RepairResult result;
              try {
                result = mesh::repair_mesh(body, {});
              } catch (const InputError& e) {
                throw InputError(a->shape, e.problem());
              }
              for (const auto& change : result.changes) status("repair: " + change);
              body = std::move(result.mesh);
            }
            mesh::ValidationOptions vo;
            vo.check_self_intersections = false;
            mesh::require_usable(mesh::validate_mesh(body, vo), a->shape);
            timings["load"] = since(start);
            surface_features::BodyParameters p;
            p.density_kg_m3 = a->density;
            p.G = a->G;
            p.period_s = a->period_hours * 3600.0;
            p.source_file = a->shape;
            p.source_digest = mesh::mesh_digest(body);
            p.units_line = loaded.units.line();
            const std::optional<surface_features::GravityMesh> gravity = gravity_mesh(body, *a, p, timings);
            const dynamics::PolyhedralGravity exact(gravity ? gravity->mesh : body, a->density, a->G);
            std::unique_ptr<dynamics::CachedField> cached;
            if (!a->no_cached_field) {
              status("[2/6] cached gravity field (" + std::to_string(exact.num_faces()) + " faces) ...");
              const auto t = std::chrono::steady_clock::now();
              dynamics::CachedFieldOptions co;
              co.outer_radius_m = -1.0;  // tables out to the hop simulator's escape radius
              if (a->field_cell_m > 0.0) co.surface_cell_m = a->field_cell_m;
              cached = std::make_unique<dynamics::CachedField>(exact, co, &body);
              timings["cached_field"] = since(t);
              const auto& st = cached->stats();
              status("      " + std::to_string(st.nodes) + " nodes, " + std::to_string(st.hermite_cells) + " Hermite and " +
                     std::to_string(st.fitted_cells) + " fitted cells, " + std::to_string(st.bytes / 1000000) + " MB, " +
                     seconds(timings["cached_field"]) + " (exact nodes " + seconds(st.node_seconds) + ", fitted cells " +
                     seconds(st.fit_seconds) + ", kernel " + dynamics::PolyhedralGravity::kernel_name() + ")");
            }
            const dynamics::GravityField& field = cached ? static_cast<const dynamics::GravityField&>(*cached) : exact;
            surface_features::SurfaceDataOptions so;
            so.spectral.count = a->eigenfunctions;
            int step = 3;
            const surface_features::SurfaceData data = surface_features::compute_surface_data(
                body, field, dynamics::Rotation::from_period(p.period_s), so, &timings, [&](const std::string& stage) {
                  status("[" + std::to_string(step++) + "/6] " + stage + " ...");
                });
            timings["total"] = since(start);
            surface_features::save_body_file(a->out, p, data, cached.get(), timings, gravity ? &*gravity : nullptr);
            std::string line = "wrote " + a->out + ":";
            for (const auto& [stage, s] : timings) line += " " + stage + " " + seconds(s) + ";";
            status(line);
          }};
}

}  // namespace hopnav::app
