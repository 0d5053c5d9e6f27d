#include "hopnav/surface_features/preprocess.hpp"

#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "hopnav/core/error.hpp"
#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/dynamics/gravity_mesh.hpp"
#include "hopnav/mesh/remesh.hpp"
#include "hopnav/mesh/validate.hpp"

namespace hopnav::surface_features {

PreprocessedBody::PreprocessedBody() = default;
PreprocessedBody::~PreprocessedBody() = default;
PreprocessedBody::PreprocessedBody(PreprocessedBody&&) noexcept = default;
PreprocessedBody& PreprocessedBody::operator=(PreprocessedBody&&) noexcept = default;

namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
std::string seconds(double s) { return fmt::format("{:.1f} s", s); }

void check(const PreprocessOptions& o) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(o.density_kg_m3)) throw InputError("--density", "the density must be a positive number [kg/m^3]");
  if (!positive(o.G)) throw InputError("--G", "G must be a positive number [m^3 kg^-1 s^-2]");
  if (!(std::isfinite(o.period_s) && o.period_s >= 0.0)) throw InputError("--period-hours", "the period must be finite and not negative");
  if (!o.spin_axis.allFinite() || !(o.spin_axis.norm() > 0.0)) throw InputError("--spin-axis", "the spin axis must be a finite, non-zero vector");
  if (o.eigenfunctions < 2 || o.eigenfunctions > 2000) throw InputError("--eigenfunctions", "between 2 and 2000");
  if (!std::isfinite(o.field_cell_m)) throw InputError("--field-cell-m", "must be finite");
  if (o.gravity_faces < 0) throw InputError("--gravity-faces", "must not be negative (0: the shape is the gravity mesh)");
  if (!std::isfinite(o.max_field_error)) throw InputError("--max-field-error", "must be finite");
  if (o.field_validation_points < 0 || o.field_validation_points > 10000000) throw InputError("field validation", "0 to 10^7 points");
}

/// The simplified gravity mesh options.gravity_faces asks for (none when it is absent or not
/// below the shape's face count) and its exact model, built once: the cached field is built from
/// the same model that was measured.
std::optional<GravityMesh> gravity_mesh(const mesh::TriMesh& shape, const PreprocessOptions& o, PreprocessedBody& out,
                                        const PreprocessProgress& say) {
  if (o.gravity_faces <= 0) return std::nullopt;
  if (o.gravity_faces >= shape.num_faces()) {
    say(fmt::format("      --gravity-faces {} is not below the shape's {} faces: the shape is the gravity mesh", o.gravity_faces,
                    shape.num_faces()));
    return std::nullopt;
  }
  const auto start = Clock::now();
  GravityMesh g;
  const dynamics::PolyhedralGravity full(shape, o.density_kg_m3, o.G);
  try {
    g.mesh = mesh::simplify_mesh(shape, o.gravity_faces);
    out.exact = std::make_unique<dynamics::PolyhedralGravity>(g.mesh, o.density_kg_m3, o.G);
    g.error = dynamics::compare_gravity_models(full, *out.exact, shape, 1.0);
  } catch (const InputError& e) {
    throw InputError("--gravity-faces", "the simplified gravity mesh: " + e.problem());
  }
  out.parameters.gravity_digest = mesh::mesh_digest(g.mesh);
  out.parameters.gravity_faces = g.mesh.num_faces();
  out.timings["gravity_mesh"] = since(start);
  say(fmt::format("      gravity mesh {} faces (contact {}): at {} points 1 m above the surface max relative g error {:.2e}, "
                  "rms {:.2e}, max angle {:.3f} deg, {}",
                  g.mesh.num_faces(), shape.num_faces(), g.error.points, g.error.max_relative, g.error.rms_relative,
                  g.error.max_angle_deg, seconds(out.timings["gravity_mesh"])));
  return g;
}

}  // namespace

PreprocessedBody preprocess_body(const mesh::TriMesh& shape, const PreprocessOptions& options, const PreprocessProgress& progress) {
  const PreprocessProgress say = progress ? progress : [](const std::string&) {};
  check(options);
  const auto start = Clock::now();
  mesh::ValidationOptions vo;
  vo.check_self_intersections = false;
  mesh::require_usable(mesh::validate_mesh(shape, vo), options.source_file);

  PreprocessedBody out;
  BodyParameters& p = out.parameters;
  p.density_kg_m3 = options.density_kg_m3;
  p.G = options.G;
  p.period_s = options.period_s;
  p.spin_axis = options.spin_axis.normalized();
  p.source_file = options.source_file;
  p.source_digest = mesh::mesh_digest(shape);
  p.units_line = options.units_line;
  out.gravity = gravity_mesh(shape, options, out, say);
  if (!out.exact) out.exact = std::make_unique<dynamics::PolyhedralGravity>(shape, p.density_kg_m3, p.G);

  if (options.cached_field) {
    say(fmt::format("[2/6] cached gravity field ({} faces) ...", out.exact->num_faces()));
    const auto t = Clock::now();
    dynamics::CachedFieldOptions co;
    co.outer_radius_m = -1.0;  // tables out to the hop simulator's escape radius
    if (options.field_cell_m > 0.0) co.surface_cell_m = options.field_cell_m;
    out.cached = std::make_unique<dynamics::CachedField>(*out.exact, co, &shape);
    out.timings["cached_field"] = since(t);
    const auto& st = out.cached->stats();
    say("      " + std::to_string(st.nodes) + " nodes, " + std::to_string(st.hermite_cells) + " Hermite and " +
        std::to_string(st.fitted_cells) + " fitted cells, " + std::to_string(st.bytes / 1000000) + " MB, " +
        seconds(out.timings["cached_field"]) + " (exact nodes " + seconds(st.node_seconds) + ", fitted cells " + seconds(st.fit_seconds) +
        ", kernel " + dynamics::PolyhedralGravity::kernel_name() + ")");
    if (options.field_validation_points > 0) {
      const auto tv = Clock::now();
      const dynamics::NearSurfaceError e = dynamics::compare_near_surface(*out.cached, *out.exact, shape, 0.1, options.field_validation_points);
      out.field_validation = e;
      out.timings["field_validation"] = since(tv);
      say(fmt::format("      held out, 0-10 cm above the surface ({} points on faces, edges, vertices): relative g error max {:.2e} "
                      "(faces {:.2e}, edges {:.2e}, vertices {:.2e}; worst {:.3f} m up), p99 {:.2e}, rms {:.2e}, {}",
                      e.points, e.max_relative, e.max_relative_faces, e.max_relative_edges, e.max_relative_vertices, e.worst_height_m,
                      e.p99_relative, e.rms_relative, seconds(out.timings["field_validation"])));
      if (options.max_field_error > 0.0 && !out.gravity && e.max_relative > options.max_field_error) {
        throw InputError("--max-field-error", fmt::format("the cached field's held-out error 0-10 cm above the surface is {:.3g} (largest "
                                                          "relative), above {:.3g}: use a smaller --field-cell-m or raise the threshold",
                                                          e.max_relative, options.max_field_error));
      }
    }
  }
  const dynamics::GravityField& field =
      out.cached ? static_cast<const dynamics::GravityField&>(*out.cached) : static_cast<const dynamics::GravityField&>(*out.exact);
  SurfaceDataOptions so;
  so.spectral.count = options.eigenfunctions;
  int step = 3;
  out.data = compute_surface_data(shape, field, dynamics::Rotation::from_period(p.period_s, p.spin_axis), so, &out.timings,
                                  [&](const std::string& stage) { say(fmt::format("[{}/6] {} ...", step++, stage)); });
  out.timings["total"] = since(start);
  return out;
}

void save_body_file(const std::filesystem::path& path, const PreprocessedBody& body) {
  save_body_file(path, body.parameters, body.data, body.cached.get(), body.timings, body.gravity ? &*body.gravity : nullptr,
                 body.field_validation ? &*body.field_validation : nullptr);
}

}  // namespace hopnav::surface_features
