#include "body_context.hpp"

#include "cli.hpp"

namespace hopnav::app {

const dynamics::GravityField& BodyContext::field() const {
  return cached ? static_cast<const dynamics::GravityField&>(*cached) : *exact;
}

BodyContext open_body(const std::string& path, bool simulator) {
  BodyContext c;
  c.body = surface_features::load_body_file(path);
  if (simulator) add_simulator(c, path);
  return c;
}

void add_simulator(BodyContext& c, const std::string& path, const dynamics::HopOptions& options) {
  const auto& p = c.body.parameters;
  c.exact = std::make_unique<dynamics::PolyhedralGravity>(c.body.gravity_mesh(), p.density_kg_m3, p.G);
  if (c.body.has_cached_field) {
    c.cached = std::make_unique<dynamics::CachedField>(surface_features::load_cached_field(path, *c.exact, c.body.data.mesh));
  } else {
    status(path + ": no cached gravity field: every step uses the exact model (slow; rerun preprocess)");
  }
  c.sim = std::make_unique<dynamics::HopSimulator>(c.body.data.mesh, c.field(), dynamics::Rotation::from_period(p.period_s, p.spin_axis), options);
}

}  // namespace hopnav::app
