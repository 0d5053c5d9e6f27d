#pragma once
/// Scenarios placed on any body by one rule, so that the demo (and a user with a new shape model)
/// gets the reference work's three kinds of task without picking coordinates by hand.
#include <string>
#include <vector>

#include "hopnav/surface_features/body.hpp"
#include "hopnav/rl/scenario.hpp"
#include "hopnav/surface_features/surface_data.hpp"

namespace hopnav::rl {

struct SiteRuleOptions {
  /// Slope is averaged over vertices within this fraction of the volume-equivalent radius R.
  double smoothing_fraction = 0.1;
  double flat_slope_deg = 8.0;      ///< "flat": smoothed slope below this
  double goal_radius_fraction = 0.12;    ///< goal radius / R (Itokawa: 20 m of 163 m)
  double hazard_radius_fraction = 0.17;  ///< hazard radius / R (Itokawa: 30 m)
  double traverse_fraction = 0.8;   ///< start-to-goal distance of the flat traverse / R (Itokawa: 133 m)
  /// Hazards on the risk scenario's half ring (0: no risk scenario). Issue 20's rule, the one
  /// scenarios/itokawa.toml's R1–R5 were placed by: five, at −90°, −45°, 0°, 45°, 90° (its
  /// `risk_half_ring` since 0.16; its `risk` has six, 45° apart within ±112.5°, measured on
  /// Itokawa alone so far, so the demo keeps the half ring: docs/learning.md "Risk").
  int risk_hazards = 5;
  /// The risk scenario's bound on P(hazard) from the start (`max_hazard`; train's --max-hazard).
  double risk_max_hazard = 0.01;
};

/// Three scenarios (four with the risk one) in the manner of scenarios/itokawa.toml (Hockman & Pavone 2017), from the
/// body's own slope and geopotential (U_eff, U > 0: lower is higher potential energy):
///  - "flat": start D on the flattest ground at the body's median level; goal B the flat vertex at
///    distance traverse_fraction·R (±0.1 R) from D whose level is closest to D's;
///  - "hazard": the same, with a hazard on the surface 55 % of the way from D to B, its radius
///    shrunk where needed to keep 0.05 R clear of the goal and of the start;
///  - "uphill": start at the deepest flat level, goal at the highest potential energy with a
///    smoothed slope below 20°;
///  - "risk" (when risk_hazards > 0): the flat traverse with the goal behind a half ring of
///    hazards of the goal radius on the side facing D, their centres 3 goal radii from B in B's
///    tangent plane (rims one goal radius from the goal's) at evenly spaced angles from −90° to
///    90° off the direction to D, each snapped to the nearest vertex; max_hazard = risk_max_hazard.
///    Every short approach from D crosses the ring, so the fastest policy takes risk.
/// Vertices are in metres (body frame). Throws InputError (source "sites") when the body has no
/// flat ground or no pair of flat vertices at the traverse distance.
std::vector<Scenario> place_scenarios(const surface_features::Body& body, const SiteRuleOptions& options = {});

/// A scenario file (the format load_scenario reads) holding `scenarios`, all with the settings
/// of the first; `shape` names the shape model's file (empty: any body) and `comment` heads it.
std::string scenarios_toml(const std::vector<Scenario>& scenarios, const std::string& shape, const std::string& comment);

}  // namespace hopnav::rl
