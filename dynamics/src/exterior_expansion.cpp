#include "exterior_expansion.hpp"

#include <Eigen/QR>
#include <cmath>

#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/core/random.hpp"
#include "polynomial.hpp"

namespace hopnav::dynamics::detail {

namespace {

/// Rows mapping the coefficients of H (monomial basis) to U and ∇U at x.
void design_rows(const ExteriorExpansion& e, const std::vector<std::array<int, 3>>& exponents, const Eigen::Vector3d& x,
                 Eigen::VectorXd& value_row, Eigen::MatrixX3d& gradient_rows) {
  const Eigen::Vector3d d = x - e.centre;
  const double r = d.norm(), R = e.radius_m;
  const Eigen::Vector3d n = d / r;
  const Eigen::Vector3d y = (R / (r * r)) * d;
  Eigen::VectorXd m;
  Eigen::MatrixX3d dm;
  monomials(exponents, y, m, dm);
  // ∇U = (R/r) [ −(H/r) n + (R/r²) (I − 2 n nᵀ) ∇H ], ∇H = dmᵀ c.
  const double s = R / r;
  value_row = s * m;
  const Eigen::Matrix3d jacobian = (R / (r * r)) * (Eigen::Matrix3d::Identity() - 2.0 * n * n.transpose());
  gradient_rows = s * (-(m / r) * n.transpose() + dm * jacobian);
}

}  // namespace

void evaluate_exterior(const Eigen::Vector3d& centre, double radius_m, int degree, const double* coefficients,
                       const Eigen::Vector3d& x, double& u, Eigen::Vector3d& g) {
  const Eigen::Vector3d d = x - centre;
  const double r = d.norm(), R = radius_m;
  const Eigen::Vector3d n = d / r;
  const Eigen::Vector3d y = (R / (r * r)) * d;
  // H and ∇H by the same branch-free power tables as the cached field's fitted cells.
  double px[16], py[16], pz[16], dpx[16], dpy[16], dpz[16];
  px[0] = py[0] = pz[0] = 1.0;
  dpx[0] = dpy[0] = dpz[0] = 0.0;
  for (int k = 1; k <= degree; ++k) {
    px[k] = px[k - 1] * y(0);
    py[k] = py[k - 1] * y(1);
    pz[k] = pz[k - 1] * y(2);
    dpx[k] = k * px[k - 1];
    dpy[k] = k * py[k - 1];
    dpz[k] = k * pz[k - 1];
  }
  double h = 0.0;
  Eigen::Vector3d dh = Eigen::Vector3d::Zero();
  std::size_t q = 0;
  for (int t = 0; t <= degree; ++t) {
    for (int a = t; a >= 0; --a) {
      for (int b = t - a; b >= 0; --b, ++q) {
        const int c = t - a - b;
        const double k = coefficients[q];
        h += k * px[a] * py[b] * pz[c];
        dh(0) += k * dpx[a] * py[b] * pz[c];
        dh(1) += k * px[a] * dpy[b] * pz[c];
        dh(2) += k * px[a] * py[b] * dpz[c];
      }
    }
  }
  const double s = R / r;
  u = s * h;
  g = s * (-(h / r) * n + (R / (r * r)) * (dh - 2.0 * n * n.dot(dh)));
}

ExteriorExpansion fit_exterior_expansion(const PolyhedralGravity& exact, double radius_m, int degree, int samples) {
  ExteriorExpansion e;
  e.centre = exact.centroid();
  e.radius_m = radius_m;
  e.degree = degree;
  const auto exponents = monomial_exponents(degree);
  const Eigen::MatrixXd basis = harmonic_basis(degree);
  // Directions uniform on the sphere, radii log-uniform over [R, 8R].
  core::Rng rng(core::stream_tag::kExteriorExpansion);
  Points3 points(samples, 3);
  for (int i = 0; i < samples; ++i) {
    const Eigen::Vector3d dir = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
    points.row(i) = (e.centre + radius_m * std::exp(rng.uniform(0.0, std::log(8.0))) * dir).transpose();
  }
  Eigen::VectorXd u;
  Points3 g;
  exact.evaluate_batch(points, u, g);
  Eigen::MatrixXd a(4 * samples, basis.cols());
  Eigen::VectorXd b(4 * samples);
  Eigen::VectorXd value_row;
  Eigen::MatrixX3d gradient_rows;
  for (int i = 0; i < samples; ++i) {
    design_rows(e, exponents, points.row(i).transpose(), value_row, gradient_rows);
    const double gn = g.row(i).norm();
    a.row(4 * i) = (value_row.transpose() * basis) / u(i);
    b(4 * i) = 1.0;
    for (int k = 0; k < 3; ++k) {
      a.row(4 * i + 1 + k) = (gradient_rows.col(k).transpose() * basis) / gn;
      b(4 * i + 1 + k) = g(i, k) / gn;
    }
  }
  const Eigen::VectorXd c = basis * a.colPivHouseholderQr().solve(b);
  e.coefficients.assign(c.data(), c.data() + c.size());
  return e;
}

}  // namespace hopnav::dynamics::detail
