#pragma once
/// Point clouds (laser altimetry, stereo photoclinometry points) to closed meshes, with PCL.
#include "hopnav/core/matrix_types.hpp"
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "hopnav/mesh/load.hpp"
#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::mesh {

/// Kept for one release: every module now names n×3 rows hopnav::Points3 (core/matrix_types.hpp).
using Points [[deprecated("use hopnav::Points3")]] = Points3;

struct LoadedPointCloud {
  Points3 points;  ///< metres
  std::string format;
  UnitsChoice units;
};

/// True when the file is a point cloud: a .pcd, or a .ply that declares vertices but no faces.
bool is_point_cloud_file(const std::filesystem::path& path);

/// Reads a .pcd or point-only .ply (PCL). Throws InputError naming the file when it is missing,
/// unreadable, empty or holds non-finite points.
LoadedPointCloud load_point_cloud(const std::filesystem::path& path, const LoadOptions& options = {});

/// A PLY polygon mesh read with PCL's reader (file units; polygons fanned into triangles), or
/// nothing when PCL cannot read it either. The fallback when assimp fails on a PLY file.
std::optional<TriMesh> read_ply_with_pcl(const std::filesystem::path& path);

struct ReconstructionOptions {
  int outlier_neighbours = 20;    ///< statistical outlier removal: neighbours per point
  double outlier_stddev = 2.5;    ///< ... and the rejection threshold in standard deviations
  int normal_neighbours = 24;     ///< neighbours for normal estimation and orientation
  int poisson_depth = 9;          ///< octree depth: cell ≈ 1.1 × extent / 2^depth
  double poisson_samples_per_node = 1.5;  ///< higher smooths noise (and sharp features) more
  int threads = 0;                ///< 0: all cores
};

struct ReconstructionResult {
  TriMesh mesh;  ///< closed, outward, largest component only [m]
  std::int64_t input_points = 0;
  std::int64_t outliers_removed = 0;
  std::vector<std::string> notes;
};

/// Statistical outlier removal, normal estimation oriented outward (minimum spanning tree
/// propagation), screened Poisson reconstruction, then the largest component oriented outward.
/// Throws InputError when fewer than 100 points remain or the surface is not closed.
ReconstructionResult reconstruct_surface(const Points3& points, const ReconstructionOptions& options = {});

}  // namespace hopnav::mesh
