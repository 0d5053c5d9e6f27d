// PCL: kept in this one file (PCL dominates build time).
#include <pcl/features/normal_3d.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "hopnav/core/error.hpp"
#include "hopnav/surface_features/multiscale.hpp"

namespace hopnav::surface_features {

Roughness roughness(const mesh::TriMesh& mesh, const Points3& normals, const MultiscaleOptions& options) {
  if (normals.rows() != mesh.num_vertices()) throw InputError("roughness", "one normal per vertex is needed");
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->resize(static_cast<std::size_t>(mesh.num_vertices()));
  // PCL works in single precision: coordinates relative to the centroid keep their resolution.
  const Eigen::RowVector3d centre = mesh.vertices.colwise().mean();
  for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v) {
    const Eigen::RowVector3d p = mesh.vertices.row(v) - centre;
    (*cloud)[static_cast<std::size_t>(v)] = pcl::PointXYZ(static_cast<float>(p(0)), static_cast<float>(p(1)), static_cast<float>(p(2)));
  }
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  const auto n = mesh.num_vertices();
  const auto scales = static_cast<Eigen::Index>(options.scales_m.size());
  Roughness out;
  out.normal_spread_deg.resize(n, scales);
  out.plane_residual.resize(n, scales);
  for (Eigen::Index s = 0; s < scales; ++s) {
    const int k = neighbours_for_scale(mesh, options.scales_m[static_cast<std::size_t>(s)], options.min_neighbours);
    tbb::parallel_for(Eigen::Index{0}, n, [&](Eigen::Index v) {
      pcl::Indices near;
      std::vector<float> d2;
      tree.nearestKSearch((*cloud)[static_cast<std::size_t>(v)], k, near, d2);
      Eigen::Vector4f plane;
      float curvature = 0.0f;
      const bool ok = pcl::computePointNormal(*cloud, near, plane, curvature);
      out.plane_residual(v, s) = ok && std::isfinite(curvature) ? static_cast<double>(curvature) : 0.0;
      Eigen::RowVector3d mean = Eigen::RowVector3d::Zero();
      for (auto i : near) mean += normals.row(i);
      mean.normalize();
      double sum = 0.0;
      for (auto i : near) {
        const double a = std::acos(std::clamp(normals.row(i).dot(mean), -1.0, 1.0));
        sum += a * a;
      }
      out.normal_spread_deg(v, s) = std::sqrt(sum / static_cast<double>(near.size())) * 180.0 / std::numbers::pi;
    });
  }
  return out;
}

}  // namespace hopnav::surface_features
