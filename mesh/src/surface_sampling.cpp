#include "hopnav/mesh/surface_sampling.hpp"

#include <algorithm>
#include <vector>

#include "hopnav/core/error.hpp"
#include "hopnav/core/random.hpp"

namespace hopnav::mesh {

SurfaceSamples sample_surface(const TriMesh& mesh, Eigen::Index count, std::uint64_t seed) {
  if (mesh.num_faces() == 0 || count < 0) throw InputError("sample_surface", "needs a mesh with faces and a count >= 0");
  Eigen::MatrixX3d normals;
  Eigen::VectorXd areas;
  face_normals_and_areas(mesh, normals, areas);
  std::vector<double> cumulative(static_cast<std::size_t>(areas.size()));
  double total = 0.0;
  for (Eigen::Index f = 0; f < areas.size(); ++f) cumulative[static_cast<std::size_t>(f)] = total += areas(f);
  core::Rng rng(seed);
  SurfaceSamples out;
  out.points.resize(count, 3);
  out.faces.resize(count);
  for (Eigen::Index i = 0; i < count; ++i) {
    const double pick = rng.uniform() * total;
    const auto f = static_cast<Eigen::Index>(
        std::min<std::ptrdiff_t>(std::lower_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin(), areas.size() - 1));
    double u = rng.uniform(), v = rng.uniform();
    if (u + v > 1.0) {
      u = 1.0 - u;
      v = 1.0 - v;
    }
    const Eigen::RowVector3d a = mesh.vertices.row(mesh.faces(f, 0)), b = mesh.vertices.row(mesh.faces(f, 1)),
                             c = mesh.vertices.row(mesh.faces(f, 2));
    out.points.row(i) = a + u * (b - a) + v * (c - a);
    out.faces(i) = static_cast<int>(f);
  }
  return out;
}

}  // namespace hopnav::mesh
