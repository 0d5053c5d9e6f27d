#pragma once
/// The interface every gravity model offers the integrator and the hop simulator.
#include <Eigen/Core>

#include "hopnav/core/matrix_types.hpp"

namespace hopnav::dynamics {

/// Newton's gravitational constant [m³ kg⁻¹ s⁻²] (CODATA 2018), the default everywhere.
inline constexpr double kGravitationalConstant = 6.67430e-11;

/// A gravity field in the body-fixed frame. Convention: potential U > 0 and acceleration g = ∇U
/// (pointing into the body), SI units (m, s).
class GravityField {
 public:
  virtual ~GravityField() = default;
  /// Potential U [m²/s²] and acceleration g [m/s²] at body-frame point x [m].
  virtual void potential_acceleration(const Eigen::Vector3d& x, double& potential,
                                      Eigen::Vector3d& acceleration) const = 0;
  /// Acceleration only [m/s²].
  [[nodiscard]] Eigen::Vector3d acceleration(const Eigen::Vector3d& x) const {
    double u = 0.0;
    Eigen::Vector3d g;
    potential_acceleration(x, u, g);
    return g;
  }
  /// Potential only [m²/s²].
  [[nodiscard]] double potential(const Eigen::Vector3d& x) const {
    double u = 0.0;
    Eigen::Vector3d g;
    potential_acceleration(x, u, g);
    return u;
  }
};

/// Uniform gravity g (constant vector) with U = g·x: for analytic checks (a flat plate).
class UniformGravity final : public GravityField {
 public:
  explicit UniformGravity(const Eigen::Vector3d& g) : g_(g) {}
  void potential_acceleration(const Eigen::Vector3d& x, double& potential, Eigen::Vector3d& acceleration) const override {
    potential = g_.dot(x);
    acceleration = g_;
  }

 private:
  Eigen::Vector3d g_;
};

/// potential_acceleration() at every row of `points` [m, body frame] into `potential` [m²/s²] and
/// `acceleration` [m/s²] (resized), in parallel (TBB): the same values as one call per point,
/// whatever the thread count.
void field_batch(const GravityField& field, const Eigen::Ref<const Points3>& points, Eigen::VectorXd& potential, Points3& acceleration);

}  // namespace hopnav::dynamics
