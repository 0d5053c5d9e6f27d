#pragma once
// What the commands that fly hops add to surface_features::Body: telling the user when a body
// file has no cached field.
#include <memory>

#include "hopnav/dynamics/hop.hpp"
#include "hopnav/surface_features/body.hpp"

namespace hopnav::app {

/// The body's hop simulator (loading its cached field); prints a status line when the file has
/// none, since every step then uses the exact model.
std::shared_ptr<const dynamics::HopSimulator> simulator_of(const surface_features::Body& body, const dynamics::HopOptions& options = {});

}  // namespace hopnav::app
