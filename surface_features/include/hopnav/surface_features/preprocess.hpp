#pragma once
/// Preprocessing as one library call: a shape in, everything later stages need about the body
/// out (what `hopnav preprocess` writes as a body file).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/surface_features/body_file.hpp"

namespace hopnav::dynamics {
class CachedField;
}  // namespace hopnav::dynamics

namespace hopnav::surface_features {

struct PreprocessOptions {
  double density_kg_m3 = 0.0;                       ///< bulk density [kg/m³] (required, > 0)
  double G = dynamics::kGravitationalConstant;      ///< [m³ kg⁻¹ s⁻²]
  double period_s = 0.0;                            ///< rotation period [s] (0: not rotating)
  Eigen::Vector3d spin_axis = Eigen::Vector3d::UnitZ();  ///< body frame (normalized here)
  int eigenfunctions = 64;                          ///< Laplace–Beltrami eigenfunctions to store
  bool cached_field = true;                         ///< build the cached gravity tables
  double field_cell_m = -1.0;  ///< cached-field cell next to the surface [m] (≤ 0: its default)
  /// Gravity from a copy of the shape simplified to about this many faces (0, or not below the
  /// shape's face count: the shape itself is the gravity mesh).
  std::int64_t gravity_faces = 0;
  /// The cached field is checked against the exact model at this many held-out points 0–10 cm above
  /// the surface (faces, edges, vertices: dynamics::compare_near_surface); preprocessing fails when
  /// the largest relative g error exceeds max_field_error (≤ 0: measured, not enforced). The
  /// default 0.01 is 2.3 × the worst measured on the shared bodies (Eros 7790 faces: 4.3e-3; Itokawa
  /// q32 2.4e-3, Kleopatra 1.9e-3, Castalia 1.6e-3; docs/physics.md), far below the 7 % GM
  /// uncertainty hops are flown with.
  /// Not enforced with a separate gravity mesh, whose thin gaps under the contact surface hold
  /// interior values by design.
  std::int64_t field_validation_points = 3000;
  double max_field_error = 0.01;
  std::string source_file;  ///< provenance: the shape file's name, recorded in the body file
  std::string units_line;   ///< provenance: what the loader assumed about the file's units
};

/// Status lines as preprocessing goes ("[2/6] cached gravity field ..."); the caller prints them.
using PreprocessProgress = std::function<void(const std::string&)>;

/// A preprocessed body: what save_body_file writes.
struct PreprocessedBody {
  BodyParameters parameters;
  SurfaceData data;
  std::optional<GravityMesh> gravity;                  ///< with gravity_faces
  std::unique_ptr<dynamics::PolyhedralGravity> exact;  ///< of the gravity mesh (the shape without one)
  std::unique_ptr<dynamics::CachedField> cached;       ///< null with cached_field = false
  std::optional<dynamics::NearSurfaceError> field_validation;  ///< with a cached field
  StageTimings timings;
  PreprocessedBody();
  ~PreprocessedBody();
  PreprocessedBody(PreprocessedBody&&) noexcept;
  PreprocessedBody& operator=(PreprocessedBody&&) noexcept;
};

/// Checks `shape` (metres, body frame; a closed, outward, usable mesh: InputError naming
/// options.source_file otherwise) and the options (InputError naming the option), then builds the
/// gravity mesh, exact and cached gravity, and the surface data (slope, multi-scale roughness,
/// spectral basis, parametrization) in the body's rotation about its spin axis. Stage times in
/// `timings`.
PreprocessedBody preprocess_body(const mesh::TriMesh& shape, const PreprocessOptions& options,
                                 const PreprocessProgress& progress = {});

/// Writes a preprocessed body as a body file, atomically.
void save_body_file(const std::filesystem::path& path, const PreprocessedBody& body);

}  // namespace hopnav::surface_features
