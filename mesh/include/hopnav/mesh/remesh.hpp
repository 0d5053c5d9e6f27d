#pragma once
/// Changing the resolution of a closed mesh: simplification and subdivision (CGAL).
#include <cstdint>

#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::mesh {

/// Simplifies a closed, manifold mesh (metres) to about `target_faces` faces by Garland–Heckbert
/// quadric edge collapse, with a normal-change filter so that no face flips. Topology, closedness
/// and orientation are kept. Throws InputError when the mesh is not a closed manifold or the
/// target is below 4 or above the current count.
TriMesh simplify_mesh(const TriMesh& mesh, std::int64_t target_faces);

struct SubdivideOptions {
  int levels = 1;  ///< subdivision steps; each multiplies the face count by 4
  /// Loop subdivision (smooth), or midpoint subdivision: every triangle split in four in its own
  /// plane, so the solid stays exactly the same (a finer contact mesh for the same gravity).
  bool smooth = true;
  /// RMS amplitude [m] of the seeded random displacement along the vertex normal added at the
  /// first level (0: pure Loop subdivision). Level k uses roughness_m · decay^(k-1), so that detail
  /// shrinks with scale like natural terrain. Each displacement is capped at 0.25 of the shortest
  /// incident edge so that no face can fold over.
  double roughness_m = 0.0;
  double decay = 0.5;
  std::uint64_t seed = 1;
};

/// Loop- or midpoint-subdivides a closed, manifold mesh (metres), optionally roughening it; the
/// result stays closed and outward. Throws InputError for a mesh that is not a closed manifold.
TriMesh subdivide_mesh(const TriMesh& mesh, const SubdivideOptions& options = {});

}  // namespace hopnav::mesh
