#pragma once
// A body file opened for simulation: its data, its gravity field (cached when the file has
// one) and the hop simulator over its mesh. Shared by the commands that fly hops.
#include <memory>
#include <string>

#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/dynamics/hop.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/surface_features/body_file.hpp"

namespace hopnav::app {

struct BodyContext {
  surface_features::BodyFile body;
  std::unique_ptr<dynamics::PolyhedralGravity> exact;
  std::unique_ptr<dynamics::CachedField> cached;
  std::unique_ptr<dynamics::HopSimulator> sim;  ///< null unless asked for
  [[nodiscard]] const dynamics::GravityField& field() const;
};

/// Loads the body file; with `simulator` also the cached field (a status line says when the file
/// has none) and the hop simulator.
BodyContext open_body(const std::string& path, bool simulator);
/// Adds the cached field and the hop simulator to a context opened without them.
void add_simulator(BodyContext& context, const std::string& path, const dynamics::HopOptions& options = {});

}  // namespace hopnav::app
