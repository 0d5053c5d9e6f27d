#pragma once
// Hop options and a gravity field shared by the dynamics and rl tests.
#include "hopnav/dynamics/gravity_field.hpp"
#include "hopnav/dynamics/hop.hpp"

namespace hopnav::test {

/// Default hop options without control noise, GM uncertainty or contact-normal tilt: analytic flights.
inline dynamics::HopOptions noiseless() {
  dynamics::HopOptions o;
  o.sigma_psi_deg = o.sigma_elevation_deg = o.sigma_speed_rel = 0.0;
  o.gm_sigma_rel = 0.0;
  o.normal_tilt_sigma_deg = 0.0;
  return o;
}

/// GM/r² towards the origin: for tests that need a body's geometry or escape, not its exact field.
class PointMass final : public dynamics::GravityField {
 public:
  explicit PointMass(double gm) : gm_(gm) {}
  void potential_acceleration(const Eigen::Vector3d& x, double& potential, Eigen::Vector3d& acceleration) const override {
    const double r = x.norm();
    potential = gm_ / r;
    acceleration = -gm_ / (r * r * r) * x;
  }

 private:
  double gm_;
};

}  // namespace hopnav::test
