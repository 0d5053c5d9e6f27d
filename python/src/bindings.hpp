// What the binding files share: the handles Python holds (pybind11 cannot hold shared_ptr<const T>,
// so each const object the libraries share travels in a small struct) and their bind functions.
#pragma once
#include <pybind11/pybind11.h>

#include <memory>
#include <string>

#include "hopnav/dynamics/hop.hpp"
#include "hopnav/rl/policy.hpp"
#include "hopnav/rl/policy_file.hpp"
#include "hopnav/rl/scenario.hpp"
#include "hopnav/surface_features/body.hpp"
#include "hopnav/surface_features/feature_map.hpp"

namespace hopnav::python {

struct BodyHandle {
  std::shared_ptr<const surface_features::Body> body;
};

struct SimulatorHandle {
  std::shared_ptr<const dynamics::HopSimulator> sim;
  std::shared_ptr<const surface_features::Body> body;  // the simulator's field and scene belong to it
};

struct FeatureMapHandle {
  std::shared_ptr<const surface_features::FeatureMap> map;
};

struct PolicyHandle {
  std::shared_ptr<const rl::Policy> policy;
  std::string name;
  rl::ActionGrid grid;
  std::shared_ptr<const dynamics::HopSimulator> sim;  // the heuristic flies its cap in it
};

/// A rest point as a dict: position (launch height above the facet), surface, normal [m, unit], facet.
pybind11::dict rest_dict(const dynamics::RestPoint& r);
/// The simulator's rest state nearest a point [m] (snapped to the closest facet).
dynamics::RestPoint rest_near(const dynamics::HopSimulator& sim, const pybind11::object& point);

void bind_geometry(pybind11::module_& m);
void bind_simulation(pybind11::module_& m);

}  // namespace hopnav::python
