#include "hopnav/dynamics/propagate.hpp"

#include <cmath>

#include "hopnav/dynamics/equations_of_motion.hpp"
#include "hopnav/core/error.hpp"

namespace hopnav::dynamics {

TrajectoryRows propagate(const GravityField& field, const Rotation& rotation, const State& initial,
                         double duration, double dt_out, const IntegratorOptions& options,
                         PropagationStats* stats) {
  if (!(duration > 0.0) || !std::isfinite(duration)) throw InputError("--duration", "must be positive");
  if (!(dt_out > 0.0) || !std::isfinite(dt_out)) throw InputError("--dt-out", "must be positive");
  if (duration / dt_out > 1e8) throw InputError("--dt-out", "more than 1e8 output rows requested");
  DormandPrince54<RotatingFrameMotion, 6> integrator(RotatingFrameMotion{field, rotation}, options);
  integrator.reset(0.0, initial);
  const auto rows = static_cast<Eigen::Index>(std::floor(duration / dt_out + 1e-9)) + 1;
  const bool extra = std::abs(static_cast<double>(rows - 1) * dt_out - duration) > 1e-9 * duration;
  TrajectoryRows out(rows + (extra ? 1 : 0), 7);
  Eigen::Index next = 0;
  auto emit_until = [&](double t_reached) {
    while (next < out.rows()) {
      const double t = next < rows ? static_cast<double>(next) * dt_out : duration;
      if (t > t_reached) break;
      const State y = next == 0 ? initial : integrator.dense(t);
      out(next, 0) = t;
      out.block<1, 6>(next, 1) = y.transpose();
      ++next;
    }
  };
  emit_until(0.0);
  while (integrator.step(duration)) emit_until(integrator.t() == duration ? duration : integrator.t());
  emit_until(duration);
  if (stats) {
    stats->accepted_steps = integrator.accepted_steps();
    stats->rejected_steps = integrator.rejected_steps();
    stats->field_evaluations = integrator.evaluations();
  }
  return out;
}

}  // namespace hopnav::dynamics
