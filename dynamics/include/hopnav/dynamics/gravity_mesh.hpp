#pragma once
/// The gravity mesh: a simplified copy of the contact mesh, and what the simplification costs.
#include <cstdint>

#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::dynamics {

/// Acceleration error of a coarser gravity model against a finer one at points near the surface.
struct GravityMeshError {
  std::int64_t points = 0;
  double height_m = 0.0;   ///< height of the points above the contact surface
  double max_relative = 0.0;
  double rms_relative = 0.0;
  double max_angle_deg = 0.0;  ///< largest angle between the two accelerations
};

/// Compares `coarse` with `fine` (same density and G) at one point per face of `surface` (the
/// contact mesh, metres), `height_m` above each face centroid along its normal, up to `max_points`
/// faces evenly spread. Parallel.
GravityMeshError compare_gravity_models(const PolyhedralGravity& fine, const PolyhedralGravity& coarse,
                                        const mesh::TriMesh& surface, double height_m = 1.0,
                                        std::int64_t max_points = 20000);

/// How far a gravity model (the cached field) is from a reference (the exact polyhedron) in the
/// layer just above the surface where hops start, bounce and slide: held-out points, not the
/// samples any fit was made from.
struct NearSurfaceError {
  std::int64_t points = 0;      ///< a third each on face interiors, on edges and at vertices
  double layer_m = 0.0;         ///< heights drawn uniformly in (0, layer_m) along the local normal
  double max_relative = 0.0;    ///< |g − g_ref| / |g_ref|
  double rms_relative = 0.0;
  double p99_relative = 0.0;
  double max_relative_faces = 0.0, max_relative_edges = 0.0, max_relative_vertices = 0.0;
  double worst_height_m = 0.0;  ///< height of the worst point
};

/// Compares `model` with `reference` at `points` random points (seeded, reproducible) above
/// `surface` (metres): uniform in area on faces (mesh::sample_surface), uniform along randomly
/// chosen edges (normal: the mean of its two vertices' area-weighted normals), and at randomly
/// chosen vertices (area-weighted normal), each lifted by a height uniform in (0, layer_m).
/// Parallel; the same result for any thread count.
NearSurfaceError compare_near_surface(const GravityField& model, const GravityField& reference, const mesh::TriMesh& surface,
                                      double layer_m = 0.1, std::int64_t points = 3000, std::uint64_t seed = 1);

}  // namespace hopnav::dynamics
