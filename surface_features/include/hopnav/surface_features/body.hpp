#pragma once
/// A body opened for use: everything later stages need about one body, owned in one place and
/// shared, so that no caller has to keep a mesh, a field or a scene alive for another object.
///
/// The rule (see surface_features/README.md): every command, benchmark and test that flies hops
/// or reads gravity gets its simulator and fields through a Body — `Body::open` for a body file,
/// `Body::create` for a body made in memory — and never builds a HopSimulator, CachedField or
/// Scene of the body's mesh by hand. One BVH per mesh and purpose per process.
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/dynamics/hop.hpp"
#include "hopnav/surface_features/body_file.hpp"

namespace hopnav::dynamics {
class CachedField;
class GravityField;
class PolyhedralGravity;
}  // namespace hopnav::dynamics
namespace hopnav::raycast {
class Scene;
}  // namespace hopnav::raycast

namespace hopnav::surface_features {

struct BodyOpenOptions {
  /// Use the cached gravity field when the file has one (else every gravity query uses the exact
  /// model). It is loaded on first use (field(), cached_field(), simulator()), so commands that
  /// only read the surface data never pay for it, and checks made before run first.
  bool cached_field = true;
};

/// Owns a body's file contents (parameters, shape, surface data), its exact gravity model, its
/// cached field (when present), and one ray-casting scene of the shape, all built at most once and
/// shared by every simulator and feature map made from it. Handed out as shared_ptr<const Body>
/// (simulators and feature maps made from it hold it alive); const member functions are
/// thread-safe.
class Body : public std::enable_shared_from_this<Body> {
 public:
  /// Opens a body file. Throws InputError naming the file (missing, not a body file, corrupt,
  /// a cached field that does not match the body).
  static std::shared_ptr<const Body> open(const std::filesystem::path& path, const BodyOpenOptions& options = {});
  /// A body made in memory (tests, benchmarks, preprocessing): `file` as load_body_file would
  /// return it, and its cached field's owner when it has one (built against `*exact`).
  static std::shared_ptr<const Body> create(BodyFile file, std::shared_ptr<const dynamics::PolyhedralGravity> exact,
                                            std::unique_ptr<const dynamics::CachedField> cached = nullptr,
                                            std::shared_ptr<const raycast::Scene> scene = nullptr);
  /// The same from the parameters and surface data alone (the exact model is built here).
  static std::shared_ptr<const Body> create(const BodyParameters& parameters, SurfaceData data);
  /// A body from a shape alone (`hopnav simulate`): `shape` [m, body frame] is both the contact
  /// and the gravity mesh; no surface fields beyond the mesh.
  static std::shared_ptr<const Body> from_shape(mesh::TriMesh shape, const BodyParameters& parameters);
  /// This body with a cached field built for it (tables out to `options`; sharing this body's
  /// exact model and scene).
  [[nodiscard]] std::shared_ptr<const Body> with_cached_field(const dynamics::CachedFieldOptions& options) const;

  ~Body();
  Body(const Body&) = delete;
  Body& operator=(const Body&) = delete;

  /// The file it was opened from (empty for a body made in memory).
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] const BodyFile& file() const { return file_; }
  [[nodiscard]] const BodyParameters& parameters() const { return file_.parameters; }
  [[nodiscard]] const SurfaceData& data() const { return file_.data; }
  /// The shape (contact mesh) [m, body frame].
  [[nodiscard]] const mesh::TriMesh& mesh() const { return file_.data.mesh; }
  /// The body's rotation (period and spin axis from the body file).
  [[nodiscard]] dynamics::Rotation rotation() const;
  /// The hop simulator's heading reference (see heading_axis).
  [[nodiscard]] Eigen::Vector3d heading_reference() const { return heading_axis(file_.parameters); }

  /// The one scene (BVH) of the shape, built on first use.
  [[nodiscard]] std::shared_ptr<const raycast::Scene> scene() const;
  /// The exact (Werner–Scheeres) model of the gravity mesh.
  [[nodiscard]] const dynamics::PolyhedralGravity& exact_field() const { return *exact_; }
  /// The cached field (loaded on first use), or null when the body has none or the options said
  /// not to use it. Throws InputError naming the file when the stored field is corrupt.
  [[nodiscard]] const dynamics::CachedField* cached_field() const;
  /// True when the cached field was asked for and the file has none (callers say so: hops then
  /// use the exact model at every step, which is slow).
  [[nodiscard]] bool cached_field_missing() const { return use_cached_ && !file_.has_cached_field; }
  /// The field hops fly in: the cached field when there is one, else the exact model.
  [[nodiscard]] const dynamics::GravityField& field() const;

  /// Heat-method geodesic distance [m] from vertex `source` to every vertex of the shape. The
  /// solver's factorization and each source's distances are kept, so every feature map made from
  /// the body (one per training candidate) shares them. Throws InputError for a mesh the heat
  /// method cannot take.
  [[nodiscard]] Eigen::VectorXd geodesic_distances_from(std::int32_t source) const;

  /// A hop simulator over the shape in field(), with the body's rotation, sharing the body's
  /// scene; it keeps the body alive.
  [[nodiscard]] std::shared_ptr<const dynamics::HopSimulator> simulator(const dynamics::HopOptions& options = {}) const;

 private:
  Body() = default;
  std::filesystem::path path_;
  BodyFile file_;
  std::shared_ptr<const dynamics::PolyhedralGravity> exact_;
  bool use_cached_ = false;  // load the file's cached field on first use
  mutable std::unique_ptr<const dynamics::CachedField> cached_;
  mutable std::once_flag cached_once_;
  mutable std::shared_ptr<const raycast::Scene> scene_;
  mutable std::once_flag scene_once_;
  struct Geodesics;
  mutable std::unique_ptr<Geodesics> geodesics_;
  mutable std::mutex geodesics_mutex_;
};

}  // namespace hopnav::surface_features
