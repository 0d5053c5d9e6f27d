#include "hopnav/dynamics/gravity_field.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace hopnav::dynamics {

void field_batch(const GravityField& field, const Eigen::Ref<const Points3>& points, Eigen::VectorXd& potential, Points3& acceleration) {
  const Eigen::Index n = points.rows();
  potential.resize(n);
  acceleration.resize(n, 3);
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, n, 256), [&](const tbb::blocked_range<Eigen::Index>& range) {
    for (Eigen::Index i = range.begin(); i != range.end(); ++i) {
      double u = 0.0;
      Eigen::Vector3d g;
      field.potential_acceleration(points.row(i).transpose(), u, g);
      potential(i) = u;
      acceleration.row(i) = g.transpose();
    }
  });
}

}  // namespace hopnav::dynamics
