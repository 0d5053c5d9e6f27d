#pragma once
/// Ray and proximity queries against a triangle mesh (Embree 3 BVH underneath; no Embree type
/// appears here). Coordinates are body-frame metres. Embree traverses in single precision; every
/// reported point, distance and barycentric is recomputed in double precision on the face found.
#include "hopnav/core/matrix_types.hpp"
#include <Eigen/Core>
#include <limits>
#include <memory>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::raycast {

/// The first intersection of a segment with the surface.
struct SegmentHit {
  double t = 0.0;  ///< fraction along the segment in [0, 1]
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   ///< [m]
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< unit outward geometric normal of the face
  std::int32_t face = -1;
  double u = 0.0, v = 0.0;  ///< barycentrics of vertices 1 and 2 of the face
};

/// The nearest surface point to a query point.
struct SurfacePoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< [m]
  std::int32_t face = -1;
  double distance = 0.0;         ///< [m], ≥ 0
  double signed_distance = 0.0;  ///< [m], negative inside the body (angle-weighted pseudo-normals)
  Eigen::Vector3d barycentric = Eigen::Vector3d::Zero();  ///< weights of the face's three vertices
};

/// Kept for one release: every module now names n×3 rows hopnav::Points3 (core/matrix_types.hpp).
using Rows [[deprecated("use hopnav::Points3")]] = Points3;

/// A BVH over one mesh; const queries are thread-safe. Holds a copy of the mesh.
class Scene {
 public:
  /// Builds a robust, high-quality BVH. Throws InternalError if Embree reports an error and
  /// InputError for an empty mesh.
  explicit Scene(const mesh::TriMesh& mesh);
  ~Scene();
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  /// First hit along the segment from → to, if any.
  [[nodiscard]] std::optional<SegmentHit> first_hit(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const;
  /// Where the segment first enters the body through a face from outside, decided in double
  /// precision: every face within half its length (plus float_margin()) of its midpoint is a
  /// candidate (Embree's BVH finds them), and one counts when the exact segment crosses its plane
  /// from the outer side within float_margin() of the triangle. Leaving the body, or starting above
  /// a face and moving away from it, is not an entry. `t` is the exact crossing fraction. The
  /// contact search of the hop simulator: cost grows with the faces near the segment, so callers
  /// keep segments short near the surface and skip those a clearance bound proves clear.
  [[nodiscard]] std::optional<SegmentHit> first_entry(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const;
  /// Eight float steps at the mesh's largest coordinate [m]: how far Embree's single precision
  /// can misplace a ray or a triangle (3e-4 m at Itokawa's 0.3 km, 0.1 m at Kleopatra's 110 km).
  [[nodiscard]] double float_margin() const;
  /// True when the segment hits the surface anywhere (cheaper than first_hit).
  [[nodiscard]] bool any_hit(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const;
  /// Nearest surface point within `max_distance` [m] (unbounded by default).
  [[nodiscard]] std::optional<SurfacePoint> closest_point(const Eigen::Vector3d& p,
                                                          double max_distance = std::numeric_limits<double>::infinity()) const;
  /// Faces with any point within `radius` [m] of p, appended to `out` (unsorted).
  void faces_within(const Eigen::Vector3d& p, double radius, std::vector<std::int32_t>& out) const;

  /// Batch first hits (parallel): rows of segment starts and ends; outputs per row t (or −1 when no
  /// hit), face (or −1), point and normal.
  void first_hits(const Points3& from, const Points3& to, Eigen::VectorXd& t, Eigen::VectorXi& face, Points3& point,
                  Points3& normal) const;
  /// Batch closest points (parallel): signed distance and face per query point.
  void closest_points(const Points3& p, Points3& point, Eigen::VectorXd& signed_distance, Eigen::VectorXi& face) const;

  [[nodiscard]] const mesh::TriMesh& mesh() const;

  /// Scenes this process has built so far (a debug counter: one BVH per mesh and purpose).
  [[nodiscard]] static std::uint64_t builds();
  /// With HOPNAV_DEBUG_SCENE_BUILDS=1 in the environment: how many scenes were built of each mesh
  /// (by mesh_digest); empty otherwise. `hopnav` prints it on exit when the variable is set.
  [[nodiscard]] static std::map<std::string, int> builds_by_mesh();

  struct Impl;  ///< opaque (Embree handles live in the .cpp)

 private:
  std::unique_ptr<Impl> impl_;
};

/// Closest point to p on triangle (a, b, c) and its barycentric weights (Ericson, Real-Time
/// Collision Detection §5.1.5). `feature`: 0–2 vertex, 3–5 edge (ab, bc, ca), 6 interior.
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                          Eigen::Vector3d& barycentric, int& feature);

}  // namespace hopnav::raycast
