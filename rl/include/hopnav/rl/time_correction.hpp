#pragma once
/// A smooth, surface-local correction to the linear time model: the model's residuals against
/// rollouts, averaged by a Gaussian kernel in space and shrunk toward 0 where few residuals lie
/// (docs/learning.md, "Time maps"). The linear features fit the time to the end of an episode up to
/// ±10–30 % per facet; that error varies slowly over the surface, so a kernel average of the
/// residuals removes most of it.
#include <Eigen/Core>

#include "hopnav/core/matrix_types.hpp"

namespace hopnav::rl {

/// c(x) = Σ_k K(|x − p_k|) sum_k / (shrinkage + Σ_k K(|x − p_k|) count_k), K(d) = exp(−d²/2h²)
/// truncated at 3h (h = bandwidth_m; Euclidean distance in the body frame, which stays within a
/// few facets of the surface at the widths used). Residuals are pooled per cell of h/2 before
/// (anchors `points`), so the cost does not grow with the rollouts. bandwidth_m = 0: no correction.
struct TimeCorrection {
  Points3 points;          ///< K × 3 anchors, body frame [m]
  Eigen::VectorXd sum_s;   ///< K: sum of the residuals pooled at each anchor [s]
  Eigen::VectorXd count;   ///< K: how many
  double bandwidth_m = 0.0;
  double shrinkage = 0.0;  ///< pseudo-residuals of 0 added to every average
  [[nodiscard]] bool empty() const { return bandwidth_m <= 0.0 || points.rows() == 0; }
};

/// The correction of residuals `residual_s` [s] (measured − model) at rest points `points` (body
/// frame, m), kernel width `bandwidth_m` > 0 [m], `shrinkage` ≥ 0 pseudo-samples.
TimeCorrection fit_time_correction(const Points3& points, const Eigen::VectorXd& residual_s, double bandwidth_m, double shrinkage);

/// c(x) [s] at each row of `x` (body frame, m); zeros for an empty correction.
Eigen::VectorXd time_correction_at(const TimeCorrection& correction, const Points3& x);

}  // namespace hopnav::rl
