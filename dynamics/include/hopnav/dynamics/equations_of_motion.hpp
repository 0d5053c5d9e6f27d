#pragma once
/// The equations of motion of a point mass in the rotating body frame.
#include "hopnav/dynamics/gravity_field.hpp"
#include "hopnav/dynamics/rotation.hpp"

namespace hopnav::dynamics {

/// dy/dt for y = (r [m], v [m/s]) in the body frame rotating with `rotation`:
/// ṙ = v, v̇ = g(r) − 2ω×v − ω×(ω×r). Holds references; both must outlive it.
struct RotatingFrameMotion {
  const GravityField& field;
  const Rotation& rotation;
  double gm_scale = 1.0;  ///< gravity multiplied by this (a hop's draw of the GM uncertainty)

  State operator()(double /*t*/, const State& y) const {
    const Eigen::Vector3d r = y.head<3>(), v = y.tail<3>();
    State dy;
    dy.head<3>() = v;
    dy.tail<3>() = rotation.acceleration(r, v, gm_scale * field.acceleration(r));
    return dy;
  }
};

}  // namespace hopnav::dynamics
