// hopnav convert SHAPE OUT: load (or reconstruct from points), optionally repair, simplify or
// subdivide, check, write.
#include <sstream>

#include "cli.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/mesh/point_cloud.hpp"
#include "hopnav/mesh/remesh.hpp"
#include "hopnav/mesh/repair.hpp"
#include "hopnav/mesh/validate.hpp"

namespace hopnav::app {
namespace {

struct ConvertArgs {
  std::string shape;
  std::string out;
  UnitsOption units;
  ThreadsOption threads;
  bool repair = false;
  double weld_tolerance = -1.0;
  std::int64_t max_hole_edges = 500;
  std::int64_t simplify = 0;
  int subdivide = 0;
  double roughness = 0.0;
  bool midpoint = false;
  std::uint64_t seed = 1;
  int poisson_depth = 9;
};

}  // namespace

Command add_convert(CLI::App& root) {
  auto a = std::make_shared<ConvertArgs>();
  CLI::App* app = root.add_subcommand(
      "convert", "Convert a shape model or point cloud to OBJ/PLY/STL, optionally repairing or remeshing it");
  app->add_option("shape", a->shape, "Input shape model, or a point cloud (.pcd, point-only .ply)")->required();
  app->add_option("out", a->out, "Output mesh (.obj, .ply binary, .stl binary), metres")->required();
  a->units.add_to(*app);
  a->threads.add_to(*app);
  app->add_flag("--repair", a->repair,
                "Weld, stitch, drop degenerate faces and small components, fill small holes, orient outward");
  app->add_option("--weld-tolerance", a->weld_tolerance,
                  "Repair: merge vertices closer than this [m] (default 1e-6 x largest extent)");
  app->add_option("--max-hole-edges", a->max_hole_edges, "Repair: fill holes with at most this many edges")
      ->default_val(500);
  auto* simplify = app->add_option("--simplify", a->simplify,
                                   "Simplify to about N faces (Garland-Heckbert)")->check(CLI::PositiveNumber);
  auto* subdivide = app->add_option("--subdivide", a->subdivide, "Loop-subdivide K times (x4 faces each)")
                        ->check(CLI::Range(1, 8));
  simplify->excludes(subdivide);
  app->add_flag("--midpoint", a->midpoint, "Subdivide by edge midpoints (the same solid, more facets) instead of Loop")->needs(subdivide);
  app->add_option("--roughness", a->roughness,
                  "Subdivide: RMS random relief [m] added at the first level, halved at each further one")
      ->needs(subdivide)
      ->check(CLI::NonNegativeNumber);
  app->add_option("--seed", a->seed, "Seed of the roughening")->default_val(1);
  app->add_option("--poisson-depth", a->poisson_depth, "Point clouds: Poisson octree depth")
      ->default_val(9)
      ->check(CLI::Range(5, 12));

  return {app, [a] {
            ThreadLimit limit(a->threads.threads);
            mesh::TriMesh body;
            if (mesh::is_point_cloud_file(a->shape)) {
              const mesh::LoadedPointCloud cloud = mesh::load_point_cloud(a->shape, a->units.load_options());
              status(a->shape + ": " + cloud.units.line());
              status(a->shape + ": " + std::to_string(cloud.points.rows()) + " points; reconstructing a surface");
              mesh::ReconstructionOptions options;
              options.poisson_depth = a->poisson_depth;
              options.threads = a->threads.threads;
              mesh::ReconstructionResult result = mesh::reconstruct_surface(cloud.points, options);
              status("removed " + std::to_string(result.outliers_removed) + " outlier points");
              for (const auto& note : result.notes) status("reconstruction: " + note);
              body = std::move(result.mesh);
            } else {
              mesh::LoadedMesh loaded = mesh::load_mesh(a->shape, a->units.load_options());
              status(a->shape + ": " + loaded.units.line());
              for (const auto& note : loaded.notes) status(a->shape + ": " + note);
              body = std::move(loaded.mesh);
            }
            if (a->repair) {
              mesh::RepairOptions options;
              options.weld_tolerance_m = a->weld_tolerance;
              options.max_hole_edges = a->max_hole_edges;
              mesh::RepairResult result;
              try {
                result = mesh::repair_mesh(body, options);
              } catch (const InputError& e) {
                throw InputError(a->shape, e.problem());
              }
              if (result.changes.empty()) status("repair: nothing to change");
              for (const auto& change : result.changes) status("repair: " + change);
              body = std::move(result.mesh);
            }
            // Remeshing needs a sound mesh, and so does every later stage: check before writing.
            mesh::require_usable(mesh::validate_mesh(body), a->shape);
            try {
              if (a->simplify > 0) {
                body = mesh::simplify_mesh(body, a->simplify);
                status("simplified to " + std::to_string(body.num_faces()) + " faces");
              } else if (a->subdivide > 0) {
                mesh::SubdivideOptions options;
                options.levels = a->subdivide;
                options.roughness_m = a->roughness;
                options.smooth = !a->midpoint;
                options.seed = a->seed;
                body = mesh::subdivide_mesh(body, options);
                status("subdivided to " + std::to_string(body.num_faces()) + " faces");
              }
            } catch (const InputError& e) {
              throw InputError(e.source().empty() ? a->shape : e.source(), e.problem());
            }
            mesh::save_mesh(body, a->out);
            status("wrote " + a->out + " (" + std::to_string(body.num_vertices()) + " vertices, " +
                   std::to_string(body.num_faces()) + " faces, metres)");
          }};
}

}  // namespace hopnav::app
