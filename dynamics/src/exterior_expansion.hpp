#pragma once
// Private: the exterior field of a body as a truncated multipole (solid-harmonic) series, fitted
// to the exact field. Used by the cached field beyond its tables, where the exact sum over every
// face would cost a thousand times more.
#include <Eigen/Core>
#include <vector>

namespace hopnav::dynamics {
class PolyhedralGravity;
}

namespace hopnav::dynamics::detail {

/// U(x) = (R/r) H(y), y = R (x − c) / r², r = |x − c|: the Kelvin transform of a harmonic
/// polynomial H of degree ≤ L is an exterior harmonic decaying like r^−(l+1) term by term, so this
/// spans exactly the multipole terms of degree ≤ L about c. Valid for r ≥ R, where |y| ≤ 1.
struct ExteriorExpansion {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< expansion centre c [m] (the centroid)
  double radius_m = 0.0;                             ///< R: valid at and beyond this distance [m]
  int degree = 0;                                    ///< L
  std::vector<double> coefficients;                  ///< of H, in the monomial basis of y

};

/// U [m²/s²] and g = ∇U [m/s²] at x (body frame, |x − c| ≥ R) of the series with centre c,
/// radius R, degree L and the (L+1)(L+2)(L+3)/6 monomial coefficients of H.
void evaluate_exterior(const Eigen::Vector3d& centre, double radius_m, int degree, const double* coefficients,
                       const Eigen::Vector3d& x, double& u, Eigen::Vector3d& g);

/// Least-squares fit of U and g (relative) at `samples` points spread over r ∈ [R, 8R] about the
/// centroid; deterministic. `radius_m` should clear the body's circumscribing sphere well (the
/// series converges like (reach / r)^(L+1)).
ExteriorExpansion fit_exterior_expansion(const PolyhedralGravity& exact, double radius_m, int degree, int samples);

}  // namespace hopnav::dynamics::detail
