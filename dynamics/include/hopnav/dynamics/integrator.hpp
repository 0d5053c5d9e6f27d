#pragma once
/// Adaptive Dormand–Prince 5(4) Runge–Kutta with a 4th-order continuous extension (dense output),
/// following Hairer, Nørsett & Wanner, "Solving ODEs I", §II.4–II.6 (DOPRI5). Written here rather
/// than taken from a library because the hop simulator must inspect every accepted step (contact
/// search on its chord) and interpolate inside it, which no available packaged integrator exposes.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "hopnav/core/error.hpp"

namespace hopnav::dynamics {

struct IntegratorOptions {
  double relative_tolerance = 1e-10;  ///< per component, relative to max(|y_old|, |y_new|)
  double absolute_tolerance = 1e-9;   ///< per component, in the state's units (m, m/s)
  /// Per-component absolute tolerances (e.g. metres for positions, m/s for velocities); when
  /// empty, `absolute_tolerance` applies to every component.
  std::vector<double> absolute_tolerances;
  double initial_step = 0.0;          ///< [s]; 0 chooses one automatically
  double max_step = std::numeric_limits<double>::infinity();  ///< [s]
  double min_step = 1e-12;            ///< [s]; smaller steps are a failure
  long max_steps = 10'000'000;        ///< accepted + rejected steps before giving up
  double safety = 0.9;                ///< step-size safety factor
};

/// Integrates y' = f(t, y) one accepted step at a time. `Rhs` is a callable
/// `Eigen::Matrix<double, N, 1>(double t, const Eigen::Matrix<double, N, 1>& y)`.
template <class Rhs, int N>
class DormandPrince54 {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;

  DormandPrince54(Rhs rhs, const IntegratorOptions& options) : rhs_(std::move(rhs)), options_(options) {
    if (!options_.absolute_tolerances.empty() && options_.absolute_tolerances.size() != static_cast<std::size_t>(N)) {
      throw InputError("integrator", "absolute_tolerances must have one entry per state component");
    }
  }

  /// Starts (or restarts, e.g. after a bounce changed the velocity) at (t0, y0).
  void reset(double t0, const Vector& y0) {
    t_ = t_prev_ = t0;
    y_ = y_prev_ = y0;
    k1_ = rhs_(t0, y0);
    ++evaluations_;
    h_ = options_.initial_step > 0.0 ? options_.initial_step : initial_step_size();
    facold_ = 1e-4;
  }

  /// Takes one accepted step, never past `t_limit`. Returns false when t_limit was already reached.
  /// Throws InternalError when the step size underflows or the step budget is spent.
  bool step(double t_limit) {
    if (!(t_limit > t_)) return false;
    bool last_rejected = false;
    for (;;) {
      if (++steps_ > options_.max_steps) throw InternalError("integrator: step budget exhausted");
      double h = std::min({h_, options_.max_step, t_limit - t_});
      const bool hits_limit = h >= t_limit - t_;
      if (hits_limit) h = t_limit - t_;
      if (h < options_.min_step && !hits_limit) throw InternalError("integrator: step size underflow");
      attempt(h);
      const double err = error_norm();
      // Lund-stabilized step-size control (Hairer's DOPRI5 defaults: beta 0.04, factors 0.2..10).
      constexpr double beta = 0.04;
      const double fac11 = std::pow(std::max(err, 1e-300), 0.2 - 0.75 * beta);
      if (err <= 1.0) {
        double fac = fac11 / std::pow(facold_, beta);
        fac = std::clamp(fac / options_.safety, 0.1, 5.0);
        double h_new = h / fac;
        if (last_rejected) h_new = std::min(h_new, h);
        facold_ = std::max(err, 1e-4);
        t_prev_ = t_;
        y_prev_ = y_;
        prepare_dense(h);
        h_prev_ = h;
        t_ = hits_limit ? t_limit : t_ + h;
        y_ = y_new_;
        k1_step_ = k1_;
        k1_ = k7_;  // first same as last
        h_ = h_new;
        ++accepted_;
        return true;
      }
      h_ = h / std::min(5.0, fac11 / options_.safety);
      last_rejected = true;
      ++rejected_;
    }
  }

  /// State at t in [t_prev(), t()] from the continuous extension of the last accepted step.
  [[nodiscard]] Vector dense(double t) const {
    if (h_prev_ == 0.0) return y_;
    const double theta = (t - t_prev_) / h_prev_;
    const double s1 = 1.0 - theta;
    return r1_ + theta * (r2_ + s1 * (r3_ + theta * (r4_ + s1 * r5_)));
  }

  [[nodiscard]] double t() const { return t_; }
  [[nodiscard]] const Vector& y() const { return y_; }
  [[nodiscard]] double t_prev() const { return t_prev_; }
  [[nodiscard]] const Vector& y_prev() const { return y_prev_; }
  /// Derivative f(t, y) at the current point (available without a new evaluation).
  [[nodiscard]] const Vector& derivative() const { return k1_; }
  /// Largest norm of components [first, first + count) over the seven stage derivatives of the
  /// last accepted step (e.g. first = 3, count = 3: the accelerations it sampled).
  [[nodiscard]] double max_stage_norm(int first, int count) const {
    double m = 0.0;
    for (const Vector* k : {&k1_step_, &k2_, &k3_, &k4_, &k5_, &k6_, &k7_}) m = std::max(m, k->segment(first, count).norm());
    return m;
  }
  [[nodiscard]] long accepted_steps() const { return accepted_; }
  [[nodiscard]] long rejected_steps() const { return rejected_; }
  [[nodiscard]] long evaluations() const { return evaluations_; }
  [[nodiscard]] double step_size() const { return h_; }

 private:
  void attempt(double h) {
    const double t = t_;
    const Vector& y = y_;
    k2_ = rhs_(t + h / 5.0, y + h * (1.0 / 5.0) * k1_);
    k3_ = rhs_(t + 3.0 * h / 10.0, y + h * (3.0 / 40.0 * k1_ + 9.0 / 40.0 * k2_));
    k4_ = rhs_(t + 4.0 * h / 5.0, y + h * (44.0 / 45.0 * k1_ - 56.0 / 15.0 * k2_ + 32.0 / 9.0 * k3_));
    k5_ = rhs_(t + 8.0 * h / 9.0, y + h * (19372.0 / 6561.0 * k1_ - 25360.0 / 2187.0 * k2_ + 64448.0 / 6561.0 * k3_ -
                                           212.0 / 729.0 * k4_));
    const Vector y6 = y + h * (9017.0 / 3168.0 * k1_ - 355.0 / 33.0 * k2_ + 46732.0 / 5247.0 * k3_ +
                               49.0 / 176.0 * k4_ - 5103.0 / 18656.0 * k5_);
    k6_ = rhs_(t + h, y6);
    y_new_ = y + h * (35.0 / 384.0 * k1_ + 500.0 / 1113.0 * k3_ + 125.0 / 192.0 * k4_ - 2187.0 / 6784.0 * k5_ +
                      11.0 / 84.0 * k6_);
    k7_ = rhs_(t + h, y_new_);
    evaluations_ += 6;
    err_ = h * (71.0 / 57600.0 * k1_ - 71.0 / 16695.0 * k3_ + 71.0 / 1920.0 * k4_ - 17253.0 / 339200.0 * k5_ +
                22.0 / 525.0 * k6_ - 1.0 / 40.0 * k7_);
  }

  [[nodiscard]] double error_norm() const {
    double sum = 0.0;
    for (int i = 0; i < N; ++i) {
      const double scale = absolute_tolerance(i) +
                           options_.relative_tolerance * std::max(std::abs(y_(i)), std::abs(y_new_(i)));
      const double e = err_(i) / scale;
      sum += e * e;
    }
    const double norm = std::sqrt(sum / N);
    return std::isfinite(norm) ? norm : 1e10;
  }

  void prepare_dense(double h) {
    constexpr double d1 = -12715105075.0 / 11282082432.0, d3 = 87487479700.0 / 32700410799.0,
                     d4 = -10690763975.0 / 1880347072.0, d5 = 701980252875.0 / 199316789632.0,
                     d6 = -1453857185.0 / 822651844.0, d7 = 69997945.0 / 29380423.0;
    const Vector diff = y_new_ - y_;
    r1_ = y_;
    r2_ = diff;
    r3_ = h * k1_ - diff;
    r4_ = diff - h * k7_ - r3_;
    r5_ = h * (d1 * k1_ + d3 * k3_ + d4 * k4_ + d5 * k5_ + d6 * k6_ + d7 * k7_);
  }

  [[nodiscard]] double absolute_tolerance(int i) const {
    return options_.absolute_tolerances.empty() ? options_.absolute_tolerance
                                                : options_.absolute_tolerances[static_cast<std::size_t>(i)];
  }

  /// Hairer's starting-step heuristic (HNW I, §II.4).
  double initial_step_size() {
    Vector sc;
    for (int i = 0; i < N; ++i) sc(i) = absolute_tolerance(i) + options_.relative_tolerance * std::abs(y_(i));
    const double d0 = std::sqrt((y_.array() / sc.array()).square().mean());
    const double d1 = std::sqrt((k1_.array() / sc.array()).square().mean());
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    h0 = std::min(h0, options_.max_step);
    const Vector k = rhs_(t_ + h0, y_ + h0 * k1_);
    ++evaluations_;
    const double d2 = std::sqrt(((k - k1_).array() / sc.array()).square().mean()) / h0;
    const double h1 = std::max(d1, d2) <= 1e-15 ? std::max(1e-6, h0 * 1e-3) : std::pow(0.01 / std::max(d1, d2), 0.2);
    return std::min({100.0 * h0, h1, options_.max_step});
  }

  Rhs rhs_;
  IntegratorOptions options_;
  double t_ = 0.0, t_prev_ = 0.0, h_ = 0.0, h_prev_ = 0.0, facold_ = 1e-4;
  Vector y_ = Vector::Zero(), y_prev_ = Vector::Zero(), y_new_ = Vector::Zero(), err_ = Vector::Zero();
  Vector k1_, k2_, k3_, k4_, k5_, k6_, k7_, k1_step_ = Vector::Zero();
  Vector r1_, r2_, r3_, r4_, r5_;
  long steps_ = 0, accepted_ = 0, rejected_ = 0, evaluations_ = 0;
};

}  // namespace hopnav::dynamics
