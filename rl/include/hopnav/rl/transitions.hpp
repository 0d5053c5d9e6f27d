#pragma once
/// The MDP of a scenario, read off a scenario-agnostic hop dataset: what each hop means (goal,
/// hazard, escape, timeout or on its way) and the reward it earns.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "hopnav/rl/hop_dataset.hpp"
#include "hopnav/rl/scenario.hpp"

namespace hopnav::rl {

/// What a hop ended in. Hazard wins over goal: a hop that touches a hazard anywhere is lost even
/// if it then comes to rest in a goal.
enum class HopEvent : std::uint8_t { none = 0, goal = 1, hazard = 2, escape = 3, timeout = 4 };
const char* to_string(HopEvent event);

/// True when `p` [m] lies in one of the balls.
bool inside_any(const std::vector<surface_features::Site>& regions, const Eigen::Vector3d& p);

/// Classifies one hop: `outcome` as in HopSamples (0 settled, 1 escaped, 2 timeout, 3 max_bounces),
/// `rest` the rest point [m], `contacts` every bounce point [m] (rows). Hazard contact first, then
/// escape; a hop still moving at a cap (2, 3) is classified by `rest`, the rest state nearest where
/// it is, like a settled one (the episode goes on from there when it lies in no region).
/// HopEvent::timeout is the episode horizon only.
HopEvent classify_hop(const Scenario& scenario, std::uint8_t outcome, const Eigen::Vector3d& rest,
                      const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>& contacts);

/// classify_hop of sample `i` of `samples` (its outcome, end point and bounce points).
HopEvent classify_sample(const Scenario& scenario, const HopSamples& samples, Eigen::Index i);

/// The reward of a hop that took `time_s` [s]: −t/t_max, plus 1 for a goal, minus λ
/// (scenario.hazard_penalty, 1 by default) for a hazard, minus max(1, λ) for an escape (the rover
/// is lost either way, so a raised hazard penalty does not make escaping the cheaper failure).
double hop_reward(const Scenario& scenario, HopEvent event, double time_s);

/// The transitions of a scenario, one row per usable sample.
struct Transitions {
  Points3 start, next;  ///< [m, body frame]; next = start for terminal rows
  Eigen::VectorXi action;
  Eigen::VectorXd reward, time_s;
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1> event;  ///< HopEvent; anything but none is terminal
  std::vector<std::int64_t> sample;  ///< the sample each row came from
  [[nodiscard]] Eigen::Index rows() const { return start.rows(); }
  /// Sizes every per-row column to `n` rows (`sample` is left to the caller).
  void resize(Eigen::Index n);
};

/// Labels every sample for `scenario`. Samples that start inside a goal or hazard are dropped
/// (those states are terminal: nothing is learned from leaving them).
Transitions label_transitions(const HopSamples& samples, const Scenario& scenario);

/// The rows `keep` of `t`, in that order.
Transitions select_rows(const Transitions& t, const std::vector<Eigen::Index>& keep);

/// The reference work's smart start: a value that is 1 in the goals and decays outside them,
/// max over goals of exp(−max(0, |s − c| − r) / length_m), per state [m].
Eigen::VectorXd goal_radial_value(const Points3& states, const Scenario& scenario, double length_m);

}  // namespace hopnav::rl
