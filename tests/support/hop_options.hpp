#pragma once
// Hop options shared by the dynamics and rl tests.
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

}  // namespace hopnav::test
