#pragma once
/// The per-body HDF5 file `hopnav preprocess` writes and every later stage reads. Layout in
/// docs/formats.md.
#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>

#include "hopnav/dynamics/gravity_mesh.hpp"
#include "hopnav/surface_features/surface_data.hpp"

namespace hopnav::dynamics {
class CachedField;
class PolyhedralGravity;
}  // namespace hopnav::dynamics

namespace hopnav::surface_features {

/// Physical parameters of a body (SI).
struct BodyParameters {
  double density_kg_m3 = 0.0;
  double G = 0.0;                                  ///< [m³ kg⁻¹ s⁻²]
  double period_s = 0.0;                           ///< rotation period (0: not rotating)
  Eigen::Vector3d spin_axis = Eigen::Vector3d::UnitZ();  ///< body frame, unit
  std::string source_file;                         ///< the shape model preprocessed
  std::string source_digest;                       ///< mesh_digest of the (repaired) shape in metres
  std::string units_line;                          ///< what the loader assumed about the input's units
  /// mesh_digest of the gravity mesh when gravity comes from a simplified copy of the shape
  /// (preprocess --gravity-faces); empty: the shape itself is the gravity mesh.
  std::string gravity_digest;
  std::int64_t gravity_faces = 0;                  ///< its face count (0: the shape's own)
};

/// A simplified gravity mesh (metres, body frame) and what it costs against the full shape at
/// points 1 m above the surface.
struct GravityMesh {
  mesh::TriMesh mesh;
  dynamics::GravityMeshError error;
};

/// The hop simulator's heading reference for this body (body frame, unit): the spin axis, or +x
/// when the body does not rotate (HopSimulator::launch_frame).
inline Eigen::Vector3d heading_axis(const BodyParameters& p) {
  return p.period_s > 0.0 && std::isfinite(p.period_s) ? Eigen::Vector3d(p.spin_axis.normalized()) : Eigen::Vector3d::UnitX();
}

/// The physical parameters as one comparable line ("density 1900 kg/m3, G …, period … s, spin axis
/// (x, y, z)", full precision, then ", gravity mesh N faces <digest>" when gravity comes from a
/// simplified mesh): datasets and policies record it, later stages compare it.
std::string body_physics(const BodyParameters& p);

/// Writes a complete body file atomically (temporary file, renamed when complete): parameters,
/// mesh, the gravity mesh and the cached gravity field (if given), surface data, stage timings.
/// `parameters.gravity_digest` and `gravity_faces` must describe `gravity` (set with it, empty and 0
/// without it); otherwise throws Error.
/// `validation` (with a cached field): its held-out error in the layer above the surface.
void save_body_file(const std::filesystem::path& path, const BodyParameters& parameters, const SurfaceData& data,
                    const dynamics::CachedField* cached, const StageTimings& timings, const GravityMesh* gravity = nullptr,
                    const dynamics::NearSurfaceError* validation = nullptr);

/// A body file read back (the cached field is loaded separately, against its exact model).
struct BodyFile {
  BodyParameters parameters;
  SurfaceData data;
  StageTimings timings;
  bool has_cached_field = false;
  std::optional<GravityMesh> gravity;  ///< present when the gravity model is a simplified mesh
  /// The cached field's held-out error against the exact model in the layer above the surface
  /// (files written since 0.3 with a cached field; preprocess measures it).
  std::optional<dynamics::NearSurfaceError> field_validation;
  /// The mesh the exact gravity model is built from: the gravity mesh, else the shape.
  [[nodiscard]] const mesh::TriMesh& gravity_mesh() const { return gravity ? gravity->mesh : data.mesh; }
};

/// Reads everything but the cached field. Throws InputError naming the file for a missing file,
/// a file that is not a hopnav body file, an unsupported version or inconsistent datasets.
BodyFile load_body_file(const std::filesystem::path& path);

/// The cached field stored in a body file, validated against `exact` (built from
/// BodyFile::gravity_mesh(): same mesh, density, G) and the contact surface `surface` (the body's
/// shape, BodyFile::data.mesh).
dynamics::CachedField load_cached_field(const std::filesystem::path& path, const dynamics::PolyhedralGravity& exact,
                                        const mesh::TriMesh& surface);

/// True when the file looks like a hopnav body file (HDF5 with the format attribute).
bool is_body_file(const std::filesystem::path& path);

}  // namespace hopnav::surface_features
