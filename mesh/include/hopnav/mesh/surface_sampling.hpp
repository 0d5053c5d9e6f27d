#pragma once
/// Random points spread uniformly by area over a triangle mesh.
#include <Eigen/Core>
#include <cstdint>

#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::mesh {

/// Points on the surface [m, body frame] and the face each lies on.
struct SurfaceSamples {
  Points3 points;
  Eigen::VectorXi faces;
};

/// `count` points uniform by area over `mesh` (face by area, then uniform barycentrics), a pure
/// function of (mesh, count, seed).
SurfaceSamples sample_surface(const TriMesh& mesh, Eigen::Index count, std::uint64_t seed);

}  // namespace hopnav::mesh
