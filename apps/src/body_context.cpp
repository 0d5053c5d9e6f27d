#include "body_context.hpp"

#include "cli.hpp"

namespace hopnav::app {

std::shared_ptr<const dynamics::HopSimulator> simulator_of(const surface_features::Body& body, const dynamics::HopOptions& options) {
  if (body.cached_field_missing()) {
    status(body.path().string() + ": no cached gravity field: every step uses the exact model (slow; rerun preprocess)");
  }
  return body.simulator(options);
}

}  // namespace hopnav::app
