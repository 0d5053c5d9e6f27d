#include "hopnav/surface_features/body_file.hpp"

#include <sstream>

#include <cmath>

#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/core/hdf5_file.hpp"
#include "hopnav/core/version.hpp"

namespace hopnav::surface_features {

std::string body_physics(const BodyParameters& p) {
  std::ostringstream s;
  s.precision(17);
  s << "density " << p.density_kg_m3 << " kg/m3, G " << p.G << ", period " << p.period_s << " s, spin axis (" << p.spin_axis(0) << ", "
    << p.spin_axis(1) << ", " << p.spin_axis(2) << ")";
  if (!p.gravity_digest.empty()) s << ", gravity mesh " << p.gravity_faces << " faces " << p.gravity_digest;
  return s.str();
}


namespace {

const core::FileFormat kFormat{"hopnav-body", 1, "body file", " (run hopnav preprocess)"};

void write_mesh(core::H5File& f, const std::string& group, const mesh::TriMesh& m) {
  f.write(group + "/vertices", m.vertices.data(), {static_cast<std::uint64_t>(m.num_vertices()), 3});
  f.write(group + "/faces", m.faces.data(), {static_cast<std::uint64_t>(m.num_faces()), 3});
}

/// The mesh under `group` (vertices n × 3, faces m × 3 int32), checked against `digest` before
/// anything uses it: shapes, indices in range, finite vertices.
mesh::TriMesh read_mesh(const core::H5File& f, const std::string& group, const std::string& digest, const std::string& file) {
  std::vector<std::uint64_t> vs, fs;
  const std::vector<double> v = f.read_doubles(group + "/vertices", &vs);
  const std::vector<std::int32_t> fc = f.read_int32(group + "/faces", &fs);
  if (vs.size() != 2 || vs[1] != 3 || fs.size() != 2 || fs[1] != 3) {
    throw InputError(file, group + "/vertices or " + group + "/faces has the wrong shape");
  }
  mesh::TriMesh m;
  m.vertices = Eigen::Map<const Points3>(v.data(), static_cast<Eigen::Index>(vs[0]), 3);
  m.faces = Eigen::Map<const mesh::Faces>(fc.data(), static_cast<Eigen::Index>(fs[0]), 3);
  if ((m.faces.array() < 0).any() || (m.faces.array() >= static_cast<std::int32_t>(m.num_vertices())).any() || !m.vertices.allFinite()) {
    throw InputError(file, group + "/faces indexes outside " + group + "/vertices, or a vertex is not finite");
  }
  if (mesh::mesh_digest(m) != digest) throw InputError(file, "the mesh stored at " + group + " does not match its digest (corrupt file)");
  return m;
}

}  // namespace

void save_body_file(const std::filesystem::path& path, const BodyParameters& p, const SurfaceData& d,
                    const dynamics::CachedField* cached, const StageTimings& timings, const GravityMesh* gravity,
                    const dynamics::NearSurfaceError* validation) {
  if (gravity ? p.gravity_digest != mesh::mesh_digest(gravity->mesh) || p.gravity_faces != gravity->mesh.num_faces()
              : !p.gravity_digest.empty() || p.gravity_faces != 0) {
    throw Error("save_body_file: gravity_digest and gravity_faces do not describe the gravity mesh");
  }
  core::AtomicFile out(path);
  {
    core::H5File f(out.temp_path(), core::H5File::Mode::create);
    core::stamp_format(f, kFormat);
    f.create_group("/body");
    f.set_attribute("/body", "density_kg_m3", p.density_kg_m3);
    f.set_attribute("/body", "G", p.G);
    f.set_attribute("/body", "period_s", p.period_s);
    f.set_attribute("/body", "spin_axis", std::vector<double>{p.spin_axis(0), p.spin_axis(1), p.spin_axis(2)});
    f.set_attribute("/body", "source_file", p.source_file);
    f.set_attribute("/body", "source_digest", p.source_digest);
    f.set_attribute("/body", "units", p.units_line);
    write_mesh(f, "/body", d.mesh);
    if (gravity) {
      f.create_group("/gravity");
      f.create_group("/gravity/mesh");
      f.set_attribute("/body", "gravity_digest", p.gravity_digest);
      f.set_attribute("/body", "gravity_faces", p.gravity_faces);
      write_mesh(f, "/gravity/mesh", gravity->mesh);
      const dynamics::GravityMeshError& e = gravity->error;
      f.set_attribute("/gravity/mesh", "compared_points", static_cast<std::int64_t>(e.points));
      f.set_attribute("/gravity/mesh", "compared_height_m", e.height_m);
      f.set_attribute("/gravity/mesh", "max_relative_error", e.max_relative);
      f.set_attribute("/gravity/mesh", "rms_relative_error", e.rms_relative);
      f.set_attribute("/gravity/mesh", "max_angle_deg", e.max_angle_deg);
    }
    if (cached) cached->save(f, "/gravity/cached_field");
    if (cached && validation) {
      const std::string g = "/gravity/cached_field";
      f.set_attribute(g, "validation_points", validation->points);
      f.set_attribute(g, "validation_layer_m", validation->layer_m);
      f.set_attribute(g, "validation_max_relative", validation->max_relative);
      f.set_attribute(g, "validation_rms_relative", validation->rms_relative);
      f.set_attribute(g, "validation_p99_relative", validation->p99_relative);
      f.set_attribute(g, "validation_max_relative_faces_edges_vertices",
                      std::vector<double>{validation->max_relative_faces, validation->max_relative_edges, validation->max_relative_vertices});
      f.set_attribute(g, "validation_worst_height_m", validation->worst_height_m);
    }
    f.create_group("/surface");
    core::write_matrix(f, "/surface/vertex_normals", d.slope.normal);
    core::write_matrix(f, "/surface/g_eff", d.slope.g_eff);
    core::write_matrix(f, "/surface/geopotential", d.slope.geopotential);
    core::write_matrix(f, "/surface/slope_deg", d.slope.slope_deg);
    core::write_matrix(f, "/surface/scales_m", Eigen::Map<const Eigen::VectorXd>(d.scales_m.data(), static_cast<Eigen::Index>(d.scales_m.size())));
    core::write_matrix(f, "/surface/slope_multiscale_deg", d.slope_multiscale_deg);
    core::write_matrix(f, "/surface/normal_spread_deg", d.roughness.normal_spread_deg);
    core::write_matrix(f, "/surface/plane_residual", d.roughness.plane_residual);
    if (d.spectral.eigenvalues.size() > 0) {
      core::write_matrix(f, "/surface/laplacian_eigenvalues", d.spectral.eigenvalues);
      core::write_matrix(f, "/surface/laplacian_eigenfunctions", d.spectral.eigenfunctions);
    }
    if (d.uv.rows() > 0) {
      const Parametrization& q = d.parametrization;
      core::write_matrix(f, "/surface/uv", d.uv);
      core::write_matrix(f, "/surface/corner_uv", q.corner_uv);
      f.set_attribute("/surface/corner_uv", "method", q.method);
      f.set_attribute("/surface/corner_uv", "seam_edges", static_cast<std::int64_t>(q.seam_edges));
      f.set_attribute("/surface/corner_uv", "flipped", static_cast<std::int64_t>(q.flipped));
      f.set_attribute("/surface/corner_uv", "overlap", q.overlap);
      f.set_attribute("/surface/corner_uv", "angle_error_mean_deg", q.angle_error_mean_deg);
      f.set_attribute("/surface/corner_uv", "angle_error_max_deg", q.angle_error_max_deg);
      f.set_attribute("/surface/corner_uv", "conformal_mean", q.conformal_mean);
      f.set_attribute("/surface/corner_uv", "area_log2_mean", q.area_log2_mean);
      f.set_attribute("/surface/corner_uv", "fill", q.fill);
    }
    f.create_group("/timings");
    for (const auto& [stage, seconds] : timings) f.set_attribute("/timings", stage, seconds);
    f.flush();
  }
  out.commit();
}

bool is_body_file(const std::filesystem::path& path) {
  try {
    const core::H5File f(path, core::H5File::Mode::read);
    return f.string_attribute("/", "format").value_or("") == kFormat.name;
  } catch (const Error&) {
    return false;
  }
}

BodyFile load_body_file(const std::filesystem::path& path) {
  const std::string name = path.string();
  const core::H5File f(path, core::H5File::Mode::read);
  core::check_format(f, kFormat);
  BodyFile b;
  BodyParameters& p = b.parameters;
  p.density_kg_m3 = f.double_attribute("/body", "density_kg_m3").value_or(-1.0);
  p.G = f.double_attribute("/body", "G").value_or(-1.0);
  p.period_s = f.double_attribute("/body", "period_s").value_or(-1.0);
  const auto axis = f.doubles_attribute("/body", "spin_axis");
  if (!(p.density_kg_m3 > 0.0) || !(p.G > 0.0) || !(p.period_s >= 0.0) || !std::isfinite(p.density_kg_m3) || !std::isfinite(p.G) ||
      !std::isfinite(p.period_s) || !axis || axis->size() != 3) {
    throw InputError(name, "missing or invalid body parameters");
  }
  p.spin_axis = Eigen::Vector3d((*axis)[0], (*axis)[1], (*axis)[2]);
  if (!p.spin_axis.allFinite() || !(p.spin_axis.norm() > 0.0)) throw InputError(name, "the spin axis must be a finite, non-zero vector");
  p.spin_axis.normalize();
  p.source_file = f.string_attribute("/body", "source_file").value_or("");
  p.source_digest = f.string_attribute("/body", "source_digest").value_or("");
  p.units_line = f.string_attribute("/body", "units").value_or("");
  SurfaceData& d = b.data;
  d.mesh = read_mesh(f, "/body", p.source_digest, name);
  const Eigen::Index n = d.mesh.num_vertices();
  d.slope.normal = core::read_matrix(f, "/surface/vertex_normals", n, 3);
  d.slope.g_eff = core::read_matrix(f, "/surface/g_eff", n, 3);
  d.slope.geopotential = core::read_matrix(f, "/surface/geopotential", n, 1).col(0);
  d.slope.slope_deg = core::read_matrix(f, "/surface/slope_deg", n, 1).col(0);
  const Eigen::VectorXd scales = core::read_matrix(f, "/surface/scales_m", -1, 1).col(0);
  d.scales_m.assign(scales.data(), scales.data() + scales.size());
  d.slope_multiscale_deg = core::read_matrix(f, "/surface/slope_multiscale_deg", n, scales.size());
  d.roughness.normal_spread_deg = core::read_matrix(f, "/surface/normal_spread_deg", n, scales.size());
  d.roughness.plane_residual = core::read_matrix(f, "/surface/plane_residual", n, scales.size());
  if ((d.slope.slope_deg.array() < 0.0).any() || (d.slope.slope_deg.array() > 180.0).any()) {
    throw InputError(name, "/surface/slope_deg holds angles outside 0-180 degrees");
  }
  if (f.exists("/surface/laplacian_eigenvalues")) {
    d.spectral.eigenvalues = core::read_matrix(f, "/surface/laplacian_eigenvalues", -1, 1).col(0);
    d.spectral.eigenfunctions = core::read_matrix(f, "/surface/laplacian_eigenfunctions", n, d.spectral.eigenvalues.size());
  }
  if (f.exists("/surface/uv")) {
    d.uv = core::read_matrix(f, "/surface/uv", n, 2);
    Parametrization& q = d.parametrization;
    q.corner_uv = core::read_matrix(f, "/surface/corner_uv", 3 * d.mesh.num_faces(), 2);
    q.vertex_uv = d.uv;
    q.method = f.string_attribute("/surface/corner_uv", "method").value_or("");
    q.seam_edges = static_cast<int>(f.int_attribute("/surface/corner_uv", "seam_edges").value_or(0));
    q.flipped = static_cast<int>(f.int_attribute("/surface/corner_uv", "flipped").value_or(0));
    q.overlap = f.double_attribute("/surface/corner_uv", "overlap").value_or(0.0);
    q.angle_error_mean_deg = f.double_attribute("/surface/corner_uv", "angle_error_mean_deg").value_or(0.0);
    q.angle_error_max_deg = f.double_attribute("/surface/corner_uv", "angle_error_max_deg").value_or(0.0);
    q.conformal_mean = f.double_attribute("/surface/corner_uv", "conformal_mean").value_or(0.0);
    q.area_log2_mean = f.double_attribute("/surface/corner_uv", "area_log2_mean").value_or(0.0);
    q.fill = f.double_attribute("/surface/corner_uv", "fill").value_or(0.0);
  }
  b.has_cached_field = f.exists("/gravity/cached_field");
  if (b.has_cached_field) {
    const std::string g = "/gravity/cached_field";
    if (const auto points = f.int_attribute(g, "validation_points")) {
      dynamics::NearSurfaceError e;
      e.points = *points;
      e.layer_m = f.double_attribute(g, "validation_layer_m").value_or(0.0);
      e.max_relative = f.double_attribute(g, "validation_max_relative").value_or(0.0);
      e.rms_relative = f.double_attribute(g, "validation_rms_relative").value_or(0.0);
      e.p99_relative = f.double_attribute(g, "validation_p99_relative").value_or(0.0);
      e.worst_height_m = f.double_attribute(g, "validation_worst_height_m").value_or(0.0);
      b.field_validation = e;
    }
  }
  p.gravity_digest = f.string_attribute("/body", "gravity_digest").value_or("");
  p.gravity_faces = f.int_attribute("/body", "gravity_faces").value_or(0);
  if (!p.gravity_digest.empty()) {
    GravityMesh g;
    g.mesh = read_mesh(f, "/gravity/mesh", p.gravity_digest, name);
    if (g.mesh.num_faces() != p.gravity_faces) throw InputError(name, "/body gravity_faces does not match /gravity/mesh (corrupt file)");
    g.error.points = f.int_attribute("/gravity/mesh", "compared_points").value_or(0);
    g.error.height_m = f.double_attribute("/gravity/mesh", "compared_height_m").value_or(0.0);
    g.error.max_relative = f.double_attribute("/gravity/mesh", "max_relative_error").value_or(0.0);
    g.error.rms_relative = f.double_attribute("/gravity/mesh", "rms_relative_error").value_or(0.0);
    g.error.max_angle_deg = f.double_attribute("/gravity/mesh", "max_angle_deg").value_or(0.0);
    b.gravity = std::move(g);
  }
  for (const char* stage : {"load", "gravity_mesh", "cached_field", "slope", "multiscale", "spectral", "parametrization", "total"}) {
    if (const auto s = f.double_attribute("/timings", stage)) b.timings[stage] = *s;
  }
  return b;
}

dynamics::CachedField load_cached_field(const std::filesystem::path& path, const dynamics::PolyhedralGravity& exact,
                                        const mesh::TriMesh& surface) {
  const core::H5File f(path, core::H5File::Mode::read);
  return dynamics::CachedField::load(f, exact, "/gravity/cached_field", &surface);
}

}  // namespace hopnav::surface_features
