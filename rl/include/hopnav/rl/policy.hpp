#pragma once
/// Hop policies: learned (greedy in a linear Q), the reference work's "hop toward the goal"
/// heuristic, and random; and the per-facet lookup table a rover would carry.
#include <Eigen/Core>
#include <memory>
#include <string>

#include "hopnav/dynamics/hop.hpp"
#include "hopnav/core/random.hpp"
#include "hopnav/rl/hop_dataset.hpp"
#include "hopnav/rl/time_correction.hpp"
#include "hopnav/surface_features/feature_map.hpp"

namespace hopnav::rl {

/// A commanded hop: heading ψ [deg] in the launch frame and speed [m/s]; `action` is the grid
/// action it came from (−1 for a continuous command).
struct HopCommand {
  double psi_deg = 0.0;
  double speed_m_s = 0.0;
  int action = -1;
};

struct Belief;

/// The command of grid action `action` (its heading and speed).
HopCommand grid_command(const ActionGrid& grid, int action);

/// A policy: a function of the rest state. act() must be thread-safe; `rng` is the episode's own
/// stream for policies that draw.
class Policy {
 public:
  virtual ~Policy() = default;
  [[nodiscard]] virtual HopCommand act(const dynamics::RestPoint& rest, core::Rng& rng) const = 0;
  /// Under localization uncertainty (EvaluationOptions::localization_sigma_m): a policy that
  /// uses_belief() is given the particle belief (localization.hpp) beside the fix; any other acts
  /// on the fix as if it were the state.
  [[nodiscard]] virtual bool uses_belief() const { return false; }
  [[nodiscard]] virtual HopCommand act_on_belief(const Belief& /*belief*/, const dynamics::RestPoint& fix, core::Rng& rng) const {
    return act(fix, rng);
  }
  [[nodiscard]] virtual std::string name() const = 0;
};

/// The heuristic's hop, pure geometry: in the plane through `position`, `goal` and the gravity
/// vector `gravity` [m/s², rotating frame, effective], the launch `direction` (unit) at
/// `elevation_deg` from `normal`, leaning toward the goal, and the speed [m/s] that reaches the
/// goal by planar projectile motion under constant gravity, capped at `speed_cap` (also when the
/// goal cannot be reached at that elevation). `reachable` is false when the cap was forced.
struct HeuristicHop {
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
  double speed_m_s = 0.0;
  bool reachable = false;
};
HeuristicHop heuristic_hop(const Eigen::Vector3d& position, const Eigen::Vector3d& normal, const Eigen::Vector3d& gravity,
                           const Eigen::Vector3d& goal, double elevation_deg, double speed_cap);

struct HeuristicOptions {
  double v_max_m_s = 0.0;  ///< the largest speed [m/s] (the action grid's)
  /// Also cap at the escape speed of the planned direction: the largest speed v whose hop, flown
  /// without control noise at v·(1 + margin_sigma·σ_speed), neither escapes nor times out (found
  /// by bisection with HopSimulator::fly on a fixed stream). The isotropic √(2 U_eff) it replaces
  /// overestimates escape on fast rotators (prograde hops gain ω×r).
  bool cap_at_escape = true;
  double margin_sigma = 3.0;  ///< speed-noise margin of the cap, in σ of HopOptions::sigma_speed_rel
  int bisection_steps = 12;   ///< halvings of the cap's bracket (2^-12 of v_max)
};

/// "Hop toward the goal" (Hockman & Pavone 2017): heuristic_hop with the local effective gravity
/// g − ω×(ω×r), toward the nearest goal centre, flown as a continuous (ψ, v) command, capped at
/// the planned direction's escape speed (HeuristicOptions::cap_at_escape).
class HeuristicPolicy final : public Policy {
 public:
  /// Goals [m, body frame]; the policy shares the simulator (its field, rotation and frames).
  HeuristicPolicy(std::shared_ptr<const dynamics::HopSimulator> sim, std::vector<Eigen::Vector3d> goals, const HeuristicOptions& options);
  [[nodiscard]] HopCommand act(const dynamics::RestPoint& rest, core::Rng& rng) const override;
  [[nodiscard]] std::string name() const override { return "heuristic"; }

 private:
  std::shared_ptr<const dynamics::HopSimulator> sim_;
  std::vector<Eigen::Vector3d> goals_;
  HeuristicOptions options_;
};

/// A uniformly random grid action every hop (a sanity floor).
class RandomPolicy final : public Policy {
 public:
  explicit RandomPolicy(const ActionGrid& grid) : grid_(grid) {}
  [[nodiscard]] HopCommand act(const dynamics::RestPoint& rest, core::Rng& rng) const override;
  [[nodiscard]] std::string name() const override { return "random"; }

 private:
  ActionGrid grid_;
};

/// Greedy in Q(s, a) = φ(s)ᵀθ_a over the grid actions.
class LearnedPolicy final : public Policy {
 public:
  /// theta is F × grid.size(); the policy shares the feature map.
  LearnedPolicy(std::shared_ptr<const surface_features::FeatureMap> features, Eigen::MatrixXd theta, const ActionGrid& grid);
  [[nodiscard]] HopCommand act(const dynamics::RestPoint& rest, core::Rng& rng) const override;
  [[nodiscard]] std::string name() const override { return "learned"; }
  /// Q(s, a) = φ(s)ᵀθ_a for each row of `states` [m, body frame]: N × grid().size().
  [[nodiscard]] Eigen::MatrixXd q_values(const Points3& states) const { return features_->evaluate(states) * theta_; }
  [[nodiscard]] const ActionGrid& grid() const { return grid_; }

 private:
  std::shared_ptr<const surface_features::FeatureMap> features_;
  Eigen::MatrixXd theta_;
  ActionGrid grid_;
};

/// The onboard table: per facet (at its centroid) the best grid action, its value
/// max(0, max_a Q) and the expected time [s] until the episode ends (the time model).
struct FacetTable {
  Eigen::VectorXi best_action;
  Eigen::VectorXd value;
  Eigen::VectorXd time_s;
};
/// `time_theta` (F × A, s; see fit_time_to_end), its `correction` and `horizon_s` [s] give time_s.
FacetTable facet_table(const surface_features::FeatureMap& features, const Eigen::MatrixXd& theta, const Eigen::MatrixXd& time_theta,
                       const TimeCorrection& correction, double horizon_s, const mesh::TriMesh& mesh);

/// The time model at each row of `phi` (N × F) for the actions `action` (N):
/// clamp(φᵢᵀ time_theta.col(aᵢ), 0, horizon_s) [s].
Eigen::VectorXd expected_time(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& time_theta, const Eigen::VectorXi& action, double horizon_s);
/// The same with the surface-local correction: clamp(that + c(xᵢ), 0, horizon_s)
/// [s], xᵢ the rows of `points` (the states φ was evaluated at; body frame, m).
Eigen::VectorXd expected_time(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& time_theta, const Eigen::VectorXi& action, double horizon_s,
                              const Points3& points, const TimeCorrection& correction);

}  // namespace hopnav::rl
