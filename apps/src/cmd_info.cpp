// hopnav info SHAPE: what a shape model is, what is wrong with it, and its mass properties.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "cli.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/mesh/mass_properties.hpp"
#include "hopnav/mesh/validate.hpp"
#include "hopnav/surface_features/body_file.hpp"

namespace hopnav::app {
namespace {

struct InfoArgs {
  std::string shape;
  UnitsOption units;
  ThreadsOption threads;
  bool json = false;
  bool skip_self_intersections = false;
  double density = 2000.0;
};

std::string yes_no(bool b) { return b ? "yes" : "no"; }

nlohmann::json vec(const Eigen::Vector3d& v) { return {v(0), v(1), v(2)}; }

nlohmann::json pairs(const std::vector<mesh::IndexPair>& p) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& x : p) a.push_back({x[0], x[1]});
  return a;
}

void print_text(const InfoArgs& args, const mesh::LoadedMesh& loaded, const mesh::MeshReport& r,
                const mesh::MassProperties& mp) {
  std::ostringstream s;
  s.precision(6);
  s << "file                 " << args.shape << "\n"
    << "format               " << loaded.format << "\n"
    << loaded.units.line().replace(0, 7, "units                ") << "\n";
  for (const auto& note : loaded.notes) s << "note                 " << note << "\n";
  s << "vertices             " << r.vertices << "\n"
    << "faces                " << r.faces << "\n"
    << "boundary edges       " << r.boundary_edges << "\n"
    << "non-manifold edges   " << r.non_manifold_edges << "\n"
    << "non-manifold verts   " << r.non_manifold_vertices << "\n"
    << "degenerate faces     " << r.degenerate_faces << "\n"
    << "self-intersections   " << (r.self_intersections < 0 ? std::string("not checked") : std::to_string(r.self_intersections)) << "\n"
    << "components           " << r.components << "\n"
    << "closed               " << yes_no(r.closed()) << "\n"
    << "manifold             " << yes_no(r.manifold()) << "\n"
    << "oriented             " << yes_no(r.oriented()) << " (consistent winding)\n"
    << "outward              " << yes_no(r.outward()) << " (signed volume " << r.signed_volume_m3 << " m^3)\n";
  const auto problems = r.problems();
  if (problems.empty()) {
    s << "problems             none\n";
  } else {
    for (const auto& p : problems) s << "problem              " << p << "\n";
  }
  const Eigen::Vector3d e = mp.box.extent();
  s << "extent               " << e(0) << " x " << e(1) << " x " << e(2) << " m\n"
    << "area                 " << mp.area_m2 << " m^2\n"
    << "volume               " << mp.volume_m3 << " m^3\n"
    << "equivalent radius    " << mp.volume_equivalent_radius_m << " m\n"
    << "density              " << mp.density_kg_m3 << " kg/m^3 (assumed; set --density)\n"
    << "mass                 " << mp.mass_kg << " kg\n"
    << "centroid             " << mp.centroid_m.transpose() << " m\n"
    << "principal moments    " << mp.principal_moments_kg_m2.transpose() << " kg m^2\n";
  for (int k = 0; k < 3; ++k) {
    s << "principal axis " << k + 1 << "     " << mp.principal_axes.col(k).transpose() << "\n";
  }
  std::cout << s.str();
}

void print_json(const InfoArgs& args, const mesh::LoadedMesh& loaded, const mesh::MeshReport& r,
                const mesh::MassProperties& mp) {
  nlohmann::json j;
  j["file"] = args.shape;
  j["format"] = loaded.format;
  j["units_assumed"] = loaded.units.name();
  j["units_detected"] = loaded.units.detected;
  j["notes"] = loaded.notes;
  j["vertices"] = r.vertices;
  j["faces"] = r.faces;
  j["boundary_edges"] = r.boundary_edges;
  j["non_manifold_edges"] = r.non_manifold_edges;
  j["non_manifold_vertices"] = r.non_manifold_vertices;
  j["inconsistent_edges"] = r.inconsistent_edges;
  j["degenerate_faces"] = r.degenerate_faces;
  j["self_intersections"] = r.self_intersections;
  j["components"] = r.components;
  j["component_faces"] = r.component_faces;
  j["closed"] = r.closed();
  j["manifold"] = r.manifold();
  j["oriented"] = r.oriented();
  j["outward"] = r.outward();
  j["problems"] = r.problems();
  j["first_boundary_edges"] = pairs(r.first_boundary_edges);
  j["first_non_manifold_edges"] = pairs(r.first_non_manifold_edges);
  j["first_self_intersections"] = pairs(r.first_self_intersections);
  j["first_degenerate_faces"] = r.first_degenerate_faces;
  j["signed_volume_m3"] = r.signed_volume_m3;
  j["volume_m3"] = mp.volume_m3;
  j["area_m2"] = mp.area_m2;
  j["extent_m"] = vec(mp.box.extent());
  j["bbox_min_m"] = vec(mp.box.min);
  j["bbox_max_m"] = vec(mp.box.max);
  j["centroid_m"] = vec(mp.centroid_m);
  j["volume_equivalent_radius_m"] = mp.volume_equivalent_radius_m;
  j["density_kg_m3"] = mp.density_kg_m3;
  j["mass_kg"] = mp.mass_kg;
  nlohmann::json inertia = nlohmann::json::array();
  for (int row = 0; row < 3; ++row) inertia.push_back(vec(mp.inertia_kg_m2.row(row).transpose()));
  j["inertia_kg_m2"] = inertia;
  j["principal_moments_kg_m2"] = vec(mp.principal_moments_kg_m2);
  nlohmann::json axes = nlohmann::json::array();
  for (int k = 0; k < 3; ++k) axes.push_back(vec(mp.principal_axes.col(k)));
  j["principal_axes"] = axes;
  std::cout << j.dump(2) << "\n";
}

/// A body file (hopnav preprocess): parameters, stages present, slope histogram.
void print_body_file(const InfoArgs& args) {
  const surface_features::BodyFile b = surface_features::load_body_file(args.shape);
  const auto& p = b.parameters;
  const auto& d = b.data;
  int bins[10] = {};
  for (Eigen::Index v = 0; v < d.slope.slope_deg.size(); ++v) ++bins[static_cast<int>(std::clamp(d.slope.slope_deg(v) / 10.0, 0.0, 9.0))];
  const double n = static_cast<double>(std::max<Eigen::Index>(d.slope.slope_deg.size(), 1));
  const mesh::MassProperties mp = mesh::mass_properties(d.mesh, p.density_kg_m3);
  if (args.json) {
    nlohmann::json j;
    j["file"] = args.shape;
    j["kind"] = "body";
    j["source_file"] = p.source_file;
    j["source_digest"] = p.source_digest;
    j["density_kg_m3"] = p.density_kg_m3;
    j["G"] = p.G;
    j["period_s"] = p.period_s;
    j["mass_kg"] = mp.mass_kg;
    j["vertices"] = d.mesh.num_vertices();
    j["faces"] = d.mesh.num_faces();
    j["cached_field"] = b.has_cached_field;
    j["gravity_faces"] = b.gravity ? b.gravity->mesh.num_faces() : d.mesh.num_faces();
    if (b.gravity) {
      const auto& e = b.gravity->error;
      j["gravity_mesh_error"] = {{"points", e.points}, {"height_m", e.height_m}, {"max_relative", e.max_relative},
                                 {"rms_relative", e.rms_relative}, {"max_angle_deg", e.max_angle_deg}};
    }
    if (b.field_validation) {
      const auto& v = *b.field_validation;
      j["cached_field_error"] = {{"points", v.points}, {"layer_m", v.layer_m}, {"max_relative", v.max_relative},
                                 {"p99_relative", v.p99_relative}, {"rms_relative", v.rms_relative}, {"worst_height_m", v.worst_height_m}};
    }
    j["eigenfunctions"] = d.spectral.eigenvalues.size();
    j["scales_m"] = d.scales_m;
    j["uv"] = d.uv.rows() > 0;
    j["timings_s"] = b.timings;
    std::vector<double> h;
    for (int k : bins) h.push_back(k / n);
    j["slope_histogram_10deg"] = h;
    j["slope_mean_deg"] = d.slope.slope_deg.mean();
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::ostringstream s;
  s.precision(6);
  s << "body file            " << args.shape << "\n"
    << "source               " << p.source_file << " (digest " << p.source_digest << ")\n"
    << "density              " << p.density_kg_m3 << " kg/m^3, G " << p.G << " m^3 kg^-1 s^-2, mass " << mp.mass_kg << " kg\n"
    << "rotation period      " << p.period_s / 3600.0 << " h about (" << p.spin_axis.transpose() << ")\n"
    << "mesh                 " << d.mesh.num_vertices() << " vertices, " << d.mesh.num_faces() << " faces\n";
  if (b.gravity) {
    const auto& e = b.gravity->error;
    s << "gravity mesh         " << b.gravity->mesh.num_faces() << " faces (simplified; at " << e.points << " points " << e.height_m
      << " m above the surface max relative g error " << e.max_relative << ", rms " << e.rms_relative << ", max angle "
      << e.max_angle_deg << " deg)\n";
  } else {
    s << "gravity mesh         the mesh itself\n";
  }
  if (b.field_validation) {
    const auto& v = *b.field_validation;
    s << "cached field error   at " << v.points << " held-out points 0-" << v.layer_m << " m above the surface: max relative " << v.max_relative
      << ", p99 " << v.p99_relative << ", rms " << v.rms_relative << "\n";
  }
  s
    << "stages               cached field " << yes_no(b.has_cached_field) << ", slope yes, multi-scale (" << d.scales_m.size()
    << " scales) yes, eigenfunctions " << d.spectral.eigenvalues.size() << ", parametrization " << yes_no(d.uv.rows() > 0) << "\n";
  if (d.uv.rows() > 0) {
    const auto& q = d.parametrization;
    s << "parametrization      " << q.method << ", seam " << q.seam_edges << " edges, " << q.flipped << " flipped, angle error mean "
      << q.angle_error_mean_deg << " deg, sigma1/sigma2 " << q.conformal_mean << ", mean |log2 area ratio| " << q.area_log2_mean
      << ", fill " << q.fill << "\n";
  }
  s << "timings              ";
  for (const auto& [stage, sec] : b.timings) s << stage << " " << sec << " s; ";
  s << "\nslope (deg)          mean " << d.slope.slope_deg.mean() << ", max " << d.slope.slope_deg.maxCoeff() << "\n";
  for (int k = 0; k < 10; ++k) {
    char line[96];
    std::snprintf(line, sizeof line, "  %3d-%-3d %5.1f %% ", 10 * k, k == 9 ? 180 : 10 * k + 10, 100.0 * bins[k] / n);
    s << line << std::string(static_cast<std::size_t>(std::lround(60.0 * bins[k] / n)), '#') << "\n";
  }
  std::cout << s.str();
}

}  // namespace

Command add_info(CLI::App& root) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* app = root.add_subcommand("info", "Report a shape model's structure, problems and mass properties, or summarize a body file (.h5)");
  app->add_option("shape", args->shape, "Shape model (OBJ, PLY, STL, OFF, glTF, PDS .tab, plate, TetGen, ICQ)")
      ->required();
  args->units.add_to(*app);
  args->threads.add_to(*app);
  app->add_flag("--json", args->json, "Print one JSON object instead of text");
  app->add_flag("--no-self-intersections", args->skip_self_intersections,
                "Skip the self-intersection test (the slowest check)");
  app->add_option("--density", args->density, "Bulk density for mass and inertia [kg/m^3]")
      ->default_val(2000.0)
      ->check(CLI::PositiveNumber);
  return {app, [args] {
            ThreadLimit limit(args->threads.threads);
            if (core::lower_extension(args->shape) == "h5" && surface_features::is_body_file(args->shape)) {
              print_body_file(*args);
              return;
            }
            const mesh::LoadedMesh loaded = mesh::load_mesh(args->shape, args->units.load_options());
            status(args->shape + ": " + loaded.units.line());
            mesh::ValidationOptions options;
            options.check_self_intersections = !args->skip_self_intersections;
            const mesh::MeshReport report = mesh::validate_mesh(loaded.mesh, options);
            const mesh::MassProperties mp = mesh::mass_properties(loaded.mesh, args->density);
            if (args->json) {
              print_json(*args, loaded, report, mp);
            } else {
              print_text(*args, loaded, report, mp);
            }
          }};
}

}  // namespace hopnav::app
