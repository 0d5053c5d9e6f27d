#include "hopnav/dynamics/hop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <numbers>
#include <limits>
#include <optional>

#include <oneapi/tbb/parallel_for.h>

#include "hopnav/dynamics/equations_of_motion.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/mesh/mass_properties.hpp"
#include "hopnav/core/random.hpp"
#include "hopnav/raycast/clearance_grid.hpp"
#include "hopnav/raycast/scene.hpp"

namespace hopnav::dynamics {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Contact {
  double time;
  Eigen::Vector3d point;
  Eigen::Vector3d normal;
  std::int32_t facet;
  double impact_speed = 0.0;  // −v·n just before the bounce
};

}  // namespace

const char* to_string(HopOutcome outcome) {
  switch (outcome) {
    case HopOutcome::settled: return "settled";
    case HopOutcome::escaped: return "escaped";
    case HopOutcome::timeout: return "timeout";
    case HopOutcome::max_bounces: return "max_bounces";
  }
  return "unknown";
}

Points3 smoothed_vertex_normals(const mesh::TriMesh& mesh, const raycast::Scene& scene, double radius_m) {
  Eigen::MatrixX3d face_normals;
  Eigen::VectorXd areas;
  mesh::face_normals_and_areas(mesh, face_normals, areas);
  Points3 normals(mesh.num_vertices(), 3);
  std::vector<std::int32_t> near;
  for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v) {
    near.clear();
    scene.faces_within(mesh.vertices.row(v).transpose(), std::max(radius_m, 0.0), near);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::int32_t f : near) sum += areas(f) * face_normals.row(f).transpose();
    normals.row(v) = sum.norm() > 0.0 ? sum.normalized().transpose() : Eigen::RowVector3d(0, 0, 1);
  }
  return normals;
}

namespace {

/// Every option checked before anything is built (the BVH and the clearance grid take seconds).
const HopOptions& checked(const HopOptions& o) {
  auto positive = [](double x) { return x > 0.0 && std::isfinite(x); };
  if (!(o.elevation_deg >= 0.0 && o.elevation_deg < 90.0)) throw InputError("hop options", "elevation must be in [0, 90) degrees");
  if (!(o.restitution_normal_min >= 0.0 && o.restitution_normal_min <= o.restitution_normal_max && o.restitution_normal_max <= 1.0)) {
    throw InputError("hop options", "normal restitution range must lie in [0, 1]");
  }
  if (!(o.restitution_tangent_min >= 0.0 && o.restitution_tangent_min <= o.restitution_tangent_max && o.restitution_tangent_max <= 1.0)) {
    throw InputError("hop options", "tangential restitution range must lie in [0, 1]");
  }
  if (!positive(o.max_time_s) || o.max_bounces < 1 || !(o.rest_speed_m_s >= 0.0) || !std::isfinite(o.rest_speed_m_s)) {
    throw InputError("hop options", "max time and bounces must be positive, rest speed non-negative");
  }
  if (!positive(o.sagitta_m) || !positive(o.contact_tolerance_m) || !(o.launch_height_m >= 0.0) || !std::isfinite(o.launch_height_m) ||
      !(o.normal_smoothing_m >= 0.0) || !std::isfinite(o.normal_smoothing_m)) {
    throw InputError("hop options", "sagitta and contact tolerances must be positive, launch height and smoothing radius non-negative");
  }
  if (!(o.normal_tilt_sigma_deg >= 0.0 && o.normal_tilt_sigma_deg < 60.0) || !(o.min_outward_fraction >= 0.0 && o.min_outward_fraction < 1.0)) {
    throw InputError("hop options", "normal tilt must be in [0, 60) degrees and the outward fraction in [0, 1)");
  }
  if (!(o.sigma_psi_deg >= 0.0) || !(o.sigma_elevation_deg >= 0.0) || !(o.sigma_speed_rel >= 0.0) || !std::isfinite(o.sigma_psi_deg) ||
      !std::isfinite(o.sigma_elevation_deg) || !std::isfinite(o.sigma_speed_rel)) {
    throw InputError("hop options", "control noise must be finite and non-negative");
  }
  if (!positive(o.relative_tolerance) || !positive(o.position_tolerance_m) || !positive(o.velocity_tolerance_m_s)) {
    throw InputError("hop options", "integrator tolerances must be positive");
  }
  if (!(o.friction_coefficient >= 0.0 && o.friction_coefficient <= 10.0)) throw InputError("hop options", "friction coefficient must be in [0, 10]");
  if (!(o.gm_sigma_rel >= 0.0 && o.gm_sigma_rel <= 0.5)) throw InputError("hop options", "GM uncertainty must be in [0, 0.5]");
  if (!(o.slide_speed_m_s >= 0.0) || !std::isfinite(o.slide_speed_m_s) || !std::isfinite(o.slide_step_m) || o.slide_step_m == 0.0 ||
      o.max_slide_steps < 1) {
    throw InputError("hop options", "slide speed must be non-negative, the slide step non-zero and the slide step budget positive");
  }
  return o;
}

}  // namespace

HopSimulator::HopSimulator(const mesh::TriMesh& contact, const GravityField& field, const Rotation& rotation,
                           const HopOptions& options)
    : HopSimulator((checked(options), std::make_shared<const raycast::Scene>(contact)), field, rotation, options) {}

HopSimulator::HopSimulator(std::shared_ptr<const raycast::Scene> scene, const GravityField& field, const Rotation& rotation,
                           const HopOptions& options)
    : scene_((checked(options), std::move(scene))), field_(&field), rotation_(rotation), options_(options) {
  if (!scene_) throw Error("HopSimulator: no scene");
  const mesh::TriMesh& contact = scene_->mesh();
  clearance_ = std::make_unique<raycast::ClearanceGrid>(*scene_);
  vertex_normals_ = smoothed_vertex_normals(contact, *scene_, options.normal_smoothing_m);
  centre_ = mesh::mass_properties(contact, 1.0).centroid_m;
  escape_radius_ = options.escape_radius_m > 0.0
                       ? options.escape_radius_m
                       : 4.0 * (contact.vertices.rowwise() - centre_.transpose()).rowwise().norm().maxCoeff();
  std::vector<double> edges;
  edges.reserve(static_cast<std::size_t>(contact.num_faces()));
  for (Eigen::Index f = 0; f < contact.num_faces(); ++f) {
    edges.push_back((contact.vertices.row(contact.faces(f, 0)) - contact.vertices.row(contact.faces(f, 1))).norm());
  }
  std::nth_element(edges.begin(), edges.begin() + static_cast<std::ptrdiff_t>(edges.size() / 2), edges.end());
  const double median_edge = edges[edges.size() / 2];
  slide_step_ = options.slide_step_m > 0.0 ? options.slide_step_m : 0.25 * median_edge;
  // Contacts are decided in double precision on candidates Embree finds in float (Scene::first_entry):
  // that needs the float rounding to be small against the facets it must tell apart.
  if (scene_->float_margin() > 0.01 * median_edge) {
    char what[256];
    std::snprintf(what, sizeof what,
                  "float rounding at this body's size (%.3g m) exceeds 1%% of its median edge (%.3g m): the contact search cannot "
                  "guarantee its tolerance; use a coarser mesh or centre it",
                  scene_->float_margin(), median_edge);
    throw InputError("contact mesh", what);
  }
}

HopSimulator::~HopSimulator() = default;
HopSimulator::HopSimulator(HopSimulator&&) noexcept = default;

const raycast::Scene& HopSimulator::scene() const { return *scene_; }

RestPoint HopSimulator::rest_point_near(const Eigen::Vector3d& p) const {
  const auto c = scene_->closest_point(p);
  const mesh::TriMesh& m = scene_->mesh();
  RestPoint r;
  r.surface = c->point;
  r.facet = c->face;
  const Eigen::Vector3d a = m.vertices.row(m.faces(c->face, 0)).transpose();
  const Eigen::Vector3d b = m.vertices.row(m.faces(c->face, 1)).transpose();
  const Eigen::Vector3d d = m.vertices.row(m.faces(c->face, 2)).transpose();
  const Eigen::Vector3d facet_normal = (b - a).cross(d - a).normalized();
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) n += c->barycentric(k) * vertex_normals_.row(m.faces(c->face, k)).transpose();
  // A smoothed normal far from the facet's (a sharp ridge) would launch into the ground.
  r.normal = (n.norm() > 0.0 && n.normalized().dot(facet_normal) > 0.3) ? Eigen::Vector3d(n.normalized()) : facet_normal;
  r.position = r.surface + options_.launch_height_m * facet_normal;
  return r;
}

std::vector<HopResult> hop_many(const HopSimulator& sim, const RestPoint& start, double psi_deg, double speed_m_s, std::uint64_t seed,
                                std::size_t runs) {
  std::vector<HopResult> results(runs);
  tbb::parallel_for(std::size_t{0}, runs, [&](std::size_t k) { results[k] = sim.hop(start, psi_deg, speed_m_s, seed, k); });
  return results;
}

LaunchFrame launch_frame(const Eigen::Vector3d& normal, const Eigen::Vector3d& reference) {
  LaunchFrame f;
  f.normal = normal;
  f.e1 = Eigen::Vector3d::UnitX();
  for (const Eigen::Vector3d& a : {reference, Eigen::Vector3d(Eigen::Vector3d::UnitX()), Eigen::Vector3d(Eigen::Vector3d::UnitY())}) {
    const Eigen::Vector3d t = a - a.dot(normal) * normal;
    if (t.norm() > 1e-3) {
      f.e1 = t.normalized();
      break;
    }
  }
  f.e2 = normal.cross(f.e1);
  return f;
}

LaunchFrame HopSimulator::launch_frame(const RestPoint& rest) const {
  const Eigen::Vector3d reference =
      rotation_.omega.norm() > 0.0 ? Eigen::Vector3d(rotation_.omega.normalized()) : Eigen::Vector3d(Eigen::Vector3d::UnitX());
  return dynamics::launch_frame(rest.normal, reference);
}

Eigen::Vector3d HopSimulator::launch_velocity(const RestPoint& rest, double psi_deg, double elevation_deg, double speed) const {
  const LaunchFrame f = launch_frame(rest);
  const double theta = elevation_deg * kDeg, psi = psi_deg * kDeg;
  return speed * (std::cos(theta) * f.normal + std::sin(theta) * (std::cos(psi) * f.e1 + std::sin(psi) * f.e2));
}

namespace {

/// Everything one hop needs while it runs.
class Flight {
 public:
  Flight(const HopSimulator& sim, core::Rng& rng, HopResult& out) : sim_(sim), rng_(rng), out_(out) {}

  void run(const RestPoint& start, const Eigen::Vector3d& launch, double gm_scale) {
    const HopOptions& o = sim_.options();
    gm_ = gm_scale;
    out_.gm_scale = gm_scale;
    // The launch direction is set from the smoothed normal; on a sharp edge it could point into
    // the start facet itself: like a rebound, it gets the missing outward component.
    Eigen::Vector3d v0 = launch;
    if (start.facet >= 0) v0 = leaving(v0, facet_normal(start.facet));
    IntegratorOptions io;
    io.relative_tolerance = o.relative_tolerance;
    io.absolute_tolerances = {o.position_tolerance_m, o.position_tolerance_m, o.position_tolerance_m,
                              o.velocity_tolerance_m_s, o.velocity_tolerance_m_s, o.velocity_tolerance_m_s};
    const GravityField& field = sim_.field();
    const Rotation& spin = sim_.rotation();
    DormandPrince54<RotatingFrameMotion, 6> integrator(RotatingFrameMotion{field, spin, gm_}, io);
    State y;
    y.head<3>() = start.position;
    y.tail<3>() = v0;
    double t = 0.0;
    if (o.record_path) path_.emplace_back(0.0, y(0), y(1), y(2));
    for (;;) {
      // One free-flight arc.
      integrator.reset(t, y);
      const double j0 = o.track_jacobi ? jacobi(y.head<3>(), y.tail<3>()) : 0.0;
      std::optional<Contact> hit;
      bool escaped = false;
      while (!hit && integrator.step(o.max_time_s)) {
        ++out_.integration_steps;
        hit = search_step(integrator);
        if (hit) break;
        if (o.record_path) path_.emplace_back(integrator.t(), integrator.y()(0), integrator.y()(1), integrator.y()(2));
        const Eigen::Vector3d r = integrator.y().head<3>();
        if ((r - sim_.centre()).norm() > sim_.escape_radius()) {
          const Eigen::Vector3d v_inertial = integrator.y().tail<3>() + spin.omega.cross(r);
          if (0.5 * v_inertial.squaredNorm() - gm_ * field.potential(r) > 0.0) {
            escaped = true;
            break;
          }
        }
      }
      if (!hit) {
        const State end = integrator.y();
        if (o.track_jacobi) out_.max_jacobi_drift = std::max(out_.max_jacobi_drift, std::abs(jacobi(end.head<3>(), end.tail<3>()) - j0) / std::abs(j0));
        finish(escaped ? HopOutcome::escaped : HopOutcome::timeout, integrator.t(), end.head<3>());
        return;
      }
      // Contact. The dense output is only 4th order, so the state at the contact comes from
      // integrating the step again up to the contact time: free flight then keeps the Jacobi
      // integral to the integrator's tolerance, not the interpolant's.
      const double t_from = integrator.t_prev();
      const State y_from = integrator.y_prev();
      integrator.reset(t_from, y_from);
      while (integrator.step(hit->time)) ++out_.integration_steps;
      const State at = integrator.y();
      if (o.track_jacobi) out_.max_jacobi_drift = std::max(out_.max_jacobi_drift, std::abs(jacobi(at.head<3>(), at.tail<3>()) - j0) / std::abs(j0));
      hit->impact_speed = -at.tail<3>().dot(hit->normal);
      contacts_.push_back(*hit);
      if (o.record_path) path_.emplace_back(hit->time, hit->point(0), hit->point(1), hit->point(2));
      const Eigen::Vector3d v_out = rebound(at.tail<3>(), hit->normal);
      // Still bouncing after the cap (slide, lift off, land again counts too): its own outcome.
      if (static_cast<int>(contacts_.size()) >= o.max_bounces) return finish(HopOutcome::max_bounces, hit->time, hit->point);
      if (v_out.dot(hit->normal) < o.slide_speed_m_s) {
        // Too slow off the surface to bounce again (the Zeno limit of ever shorter bounces): slide.
        const SlideEnd s = slide(hit->point, hit->facet, v_out, hit->time);
        if (s.kind == SlideEnd::rest) return finish(HopOutcome::settled, s.t, s.point);
        if (s.kind == SlideEnd::timeout) return finish(HopOutcome::timeout, s.t, s.point);
        t = s.t;  // lifted off (a convex edge, or nothing presses it down): fly on
        y.head<3>() = s.point + o.launch_height_m * facet_normal(s.facet);
        y.tail<3>() = s.v;
        continue;
      }
      t = hit->time;
      y.head<3>() = hit->point + o.launch_height_m * hit->normal;
      y.tail<3>() = leaving(v_out, hit->normal);
    }
  }

 private:
  struct SlideEnd {
    enum Kind { rest, lifted, timeout } kind;
    double t;
    Eigen::Vector3d point, v;
    std::int32_t facet;
  };

  double jacobi(const Eigen::Vector3d& r, const Eigen::Vector3d& v) const {
    return sim_.rotation().jacobi(r, v, gm_ * sim_.field().potential(r));
  }

  Eigen::Vector3d facet_normal(std::int32_t f) const {
    const mesh::TriMesh& m = sim_.scene().mesh();
    const Eigen::Vector3d a = m.vertices.row(m.faces(f, 0)), b = m.vertices.row(m.faces(f, 1)), c = m.vertices.row(m.faces(f, 2));
    return (b - a).cross(c - a).normalized();
  }

  /// v with the outward component along n raised to min_outward_fraction of its speed.
  Eigen::Vector3d leaving(Eigen::Vector3d v, const Eigen::Vector3d& n) const {
    const double floor = sim_.options().min_outward_fraction * v.norm(), normal_part = v.dot(n);
    if (normal_part < floor) v += (floor - normal_part) * n;
    return v;
  }

  /// The first contact on the arc of the last accepted step, if any. The step's chord is split
  /// until the arc strays less than the sagitta tolerance from each piece; a hit piece is bisected
  /// on the dense-output arc until it is shorter than the contact tolerance. Contacts are entries
  /// through a face decided in double precision (Scene::first_entry).
  template <class Integrator>
  std::optional<Contact> search_step(const Integrator& integrator) {
    const HopOptions& o = sim_.options();
    const double t0 = integrator.t_prev(), t1 = integrator.t(), h = t1 - t0;
    // A bound on |r''| over the step: the largest acceleration any of its seven stages sampled,
    // with a margin of 2 for the variation between them (the steps are short against the time
    // over which gravity changes: the integrator's error control keeps them so).
    const double accel = 2.0 * std::max(integrator.max_stage_norm(3, 3), 1e-12);
    // An arc with |r''| ≤ A strays at most A h²/8 from its chord.
    const double sagitta = accel * h * h / 8.0;
    const Eigen::Vector3d p0 = integrator.y_prev().template head<3>(), p1 = integrator.y().template head<3>();
    const std::optional<Contact> hit = first_contact(integrator, p0, p1, sagitta);
    // The debug hook checks the arc actually flown: up to the contact, if there is one.
    if (o.check_arcs) check_arc(integrator, hit ? hit->time : t1);
    return hit;
  }

  template <class Integrator>
  std::optional<Contact> first_contact(const Integrator& integrator, const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double sagitta) {
    const HopOptions& o = sim_.options();
    const raycast::Scene& scene = sim_.scene();
    const double t0 = integrator.t_prev(), t1 = integrator.t(), h = t1 - t0;
    // Every point of the arc lies within the chord's length plus that of the step's start:
    // where the clearance grid guarantees more room, no segment query is needed.
    if (sim_.clearance().lower_bound(p0) > (p1 - p0).norm() + sagitta) {
      ++out_.clear_steps;
      return std::nullopt;
    }
    // No clamp: a long step near the terrain is split as finely as its sagitta needs.
    const double split = std::ceil(std::sqrt(sagitta / o.sagitta_m));
    if (!std::isfinite(split) || split > 1e7) throw InternalError("hop: a step's sagitta cannot be resolved (non-finite or > 1e7 pieces)");
    const int pieces = std::max(1, static_cast<int>(split));
    double ta = t0;
    Eigen::Vector3d qa = p0;
    for (int k = 1; k <= pieces; ++k) {
      const double tb = k == pieces ? t1 : t0 + h * k / pieces;
      const Eigen::Vector3d qb = k == pieces ? p1 : Eigen::Vector3d(integrator.dense(tb).template head<3>());
      // A piece that starts farther from the terrain than its own length cannot reach it.
      if (sim_.clearance().lower_bound(qa) > (qb - qa).norm()) {
        ta = tb;
        qa = qb;
        continue;
      }
      ++out_.segment_queries;
      if (auto hit = scene.first_entry(qa, qb)) {
        double lo = ta, hi = tb;
        Eigen::Vector3d qlo = qa, qhi = qb;
        raycast::SegmentHit best = *hit;
        // At most 200 halvings, and never below the spacing of doubles (a tolerance finer than that
        // cannot be met).
        for (int halvings = 0; (qhi - qlo).norm() > o.contact_tolerance_m && halvings < 200; ++halvings) {
          const double tm = 0.5 * (lo + hi);
          if (!(tm > lo && tm < hi)) break;
          const Eigen::Vector3d qm = integrator.dense(tm).template head<3>();
          ++out_.segment_queries;
          if (auto first = scene.first_entry(qlo, qm)) {
            hi = tm;
            qhi = qm;
            best = *first;
            continue;
          }
          ++out_.segment_queries;
          auto second = scene.first_entry(qm, qhi);
          if (!second) break;  // the arc grazes: keep the chord's hit
          lo = tm;
          qlo = qm;
          best = *second;
        }
        return Contact{lo + std::clamp(best.t, 0.0, 1.0) * (hi - lo), best.point, best.normal, best.face};
      }
      ta = tb;
      qa = qb;
    }
    return std::nullopt;
  }

  /// The debug hook: the minimum signed distance (double precision) of the arc of the last step
  /// up to `until`. Sampled at 16 points to bracket it, then the minimum itself is found by
  /// golden-section search in the bracket around the lowest sample (40 iterations: 1e-8 of the bracket).
  template <class Integrator>
  void check_arc(const Integrator& integrator, double until) {
    const double t0 = integrator.t_prev(), h = until - t0;
    auto depth = [&](double t) {
      const auto c = sim_.scene().closest_point(integrator.dense(t).template head<3>(), 10.0);
      return c ? c->signed_distance : 10.0;
    };
    int lowest = 0;
    double low = depth(t0);
    for (int k = 1; k <= 16; ++k) {
      const double d = depth(t0 + h * k / 16.0);
      if (d < low) {
        low = d;
        lowest = k;
      }
    }
    double a = t0 + h * std::max(lowest - 1, 0) / 16.0, b = t0 + h * std::min(lowest + 1, 16) / 16.0;
    constexpr double kPhi = 0.6180339887498949;
    double c = b - kPhi * (b - a), d = a + kPhi * (b - a), fc = depth(c), fd = depth(d);
    for (int it = 0; it < 40; ++it) {
      if (fc < fd) {
        b = d;
        d = c;
        fd = fc;
        c = b - kPhi * (b - a);
        fc = depth(c);
      } else {
        a = c;
        c = d;
        fc = fd;
        d = a + kPhi * (b - a);
        fd = depth(d);
      }
    }
    out_.deepest_m = std::min({out_.deepest_m, low, fc, fd});
  }

  /// An impact with a randomly tilted contact normal n: normal restitution e_n and a tangential
  /// impulse that would keep e_t of the tangential speed, capped by Coulomb's bound μ(1 + e_n)|v_n|.
  /// The result is not yet forced off the facet (`leaving` does that for a flight).
  Eigen::Vector3d rebound(const Eigen::Vector3d& v, const Eigen::Vector3d& facet_normal) {
    const HopOptions& o = sim_.options();
    const Eigen::Vector3d helper = std::abs(facet_normal(0)) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    const Eigen::Vector3d t1 = facet_normal.cross(helper).normalized(), t2 = facet_normal.cross(t1);
    const double sigma = std::tan(o.normal_tilt_sigma_deg * kDeg);
    Eigen::Vector3d n = (facet_normal + sigma * (rng_.normal() * t1 + rng_.normal() * t2)).normalized();
    if (v.dot(n) >= 0.0) n = facet_normal;  // not approaching the tilted plane: no tilt
    const double en = rng_.uniform(o.restitution_normal_min, o.restitution_normal_max);
    const double et = rng_.uniform(o.restitution_tangent_min, o.restitution_tangent_max);
    const Eigen::Vector3d out = impulse(v, n, en, et);
    // Off a tilted micro-facet the rebound can point into the facet itself: that is a second
    // impact at once, on the facet, with the same coefficients.
    return out.dot(facet_normal) < 0.0 ? impulse(out, facet_normal, en, et) : out;
  }

  /// One impact on a plane with unit normal n: v_n → −e_n v_n; the tangential impulse would leave
  /// e_t of v_t but is at most μ times the normal one, |Δv_t| ≤ μ(1 + e_n)|v_n| (Coulomb).
  Eigen::Vector3d impulse(const Eigen::Vector3d& v, const Eigen::Vector3d& n, double en, double et) const {
    const double vn = std::min(v.dot(n), 0.0);
    const Eigen::Vector3d vt = v - v.dot(n) * n;
    const double speed_t = vt.norm();
    const double dvt = std::min((1.0 - et) * speed_t, sim_.options().friction_coefficient * (1.0 + en) * -vn);
    const Eigen::Vector3d out_t = speed_t > 0.0 ? Eigen::Vector3d(vt * (1.0 - dvt / speed_t)) : Eigen::Vector3d::Zero();
    return -en * vn * n + out_t;
  }

  /// Whether a rover at rest at p (on `facet`, effective gravity a0 with v = 0) stays: the pull
  /// along the surface within μ times the push into it, on its facet or on the smoothed normal
  /// (its footprint straddles facets, e.g. in a crease).
  bool stable(const Eigen::Vector3d& p, std::int32_t facet, const Eigen::Vector3d& a0) const {
    const double mu = sim_.options().friction_coefficient;
    auto holds = [&](const Eigen::Vector3d& n) {
      const double an = a0.dot(n);
      return an < 0.0 && (a0 - an * n).norm() <= mu * -an;
    };
    return holds(facet_normal(facet)) || holds(sim_.rest_point_near(p).normal);
  }

  /// Sliding on the facets under gravity, the rotating frame's forces and kinetic friction μN,
  /// from p (on `facet`) with velocity v, until at rest and stable, lifted off (nothing presses
  /// it onto the surface), or out of time. Steps of at most the slide step along the surface; a
  /// step that friction ends stops exactly there. Crossing onto another facet keeps the velocity's
  /// part in the new plane (an inelastic edge: assumption).
  SlideEnd slide(Eigen::Vector3d p, std::int32_t facet, Eigen::Vector3d v, double t) {
    const HopOptions& o = sim_.options();
    const Rotation& spin = sim_.rotation();
    const double mu = o.friction_coefficient, step_length = sim_.slide_step();
    Eigen::Vector3d n = facet_normal(facet);
    v -= v.dot(n) * n;
    ++out_.slides;
    for (int step = 0;; ++step) {
      if (step >= o.max_slide_steps) {  // still moving: not a rest
        out_.slide_capped = true;
        return {SlideEnd::timeout, t, p, v, facet};
      }
      if (t >= o.max_time_s) return {SlideEnd::timeout, t, p, v, facet};
      const Eigen::Vector3d r = p + o.launch_height_m * n;
      const Eigen::Vector3d g = gm_ * sim_.field().acceleration(r);
      const Eigen::Vector3d a = spin.acceleration(r, v, g);
      const double an = a.dot(n);
      if (an >= 0.0) return {SlideEnd::lifted, t, p, v, facet};
      const double speed = v.norm();
      if (speed < o.rest_speed_m_s && stable(p, facet, spin.acceleration(r, Eigen::Vector3d::Zero(), g))) {
        return {SlideEnd::rest, t, p, Eigen::Vector3d::Zero(), facet};
      }
      const Eigen::Vector3d along = a - an * n;
      if (speed == 0.0 && along.norm() <= mu * -an) return {SlideEnd::rest, t, p, Eigen::Vector3d::Zero(), facet};
      // Kinetic friction opposes the sliding velocity (from rest: the pull along the surface).
      const Eigen::Vector3d against = speed > 0.0 ? Eigen::Vector3d(-v / speed) : Eigen::Vector3d(-along.normalized());
      const Eigen::Vector3d acc = along + mu * -an * against;
      double dt = std::sqrt(2.0 * step_length / std::max(acc.norm(), 1e-300));
      if (speed > 0.0) {
        dt = std::min(dt, step_length / speed);
        const double rate = -acc.dot(against);  // d|v|/dt
        if (rate < 0.0) dt = std::min(dt, speed / -rate);
      }
      dt = std::min(dt, o.max_time_s - t);
      const Eigen::Vector3d q = p + v * dt + 0.5 * dt * dt * acc;
      Eigen::Vector3d v_new = v + dt * acc;
      if (speed > 0.0 && v_new.dot(v) < 0.0) v_new -= v_new.dot(against) * against;  // friction stops, never reverses
      t += dt;
      out_.slide_m += (q - p).norm();
      out_.slide_time_s += dt;
      const auto c = sim_.scene().closest_point(q);
      if (c->face != facet) {
        // Past a convex edge the step's end lies above the surface: more than the launch height, and
        // the rover leaves it (a polyhedral crest has no radius to hold it); less, it follows the
        // next facet, keeping the velocity's part in its plane (an inelastic edge: assumption).
        if (c->signed_distance > o.launch_height_m) {
          out_.slide_m -= (q - p).norm();  // counted as flight, not slide
          return {SlideEnd::lifted, t, q - o.launch_height_m * n, v_new, facet};
        }
        facet = c->face;
        n = facet_normal(facet);
      }
      p = c->point;
      v = v_new - v_new.dot(n) * n;
      if (o.record_path) path_.emplace_back(t, p(0), p(1), p(2));
    }
  }

  void finish(HopOutcome outcome, double time, const Eigen::Vector3d& where) {
    out_.outcome = outcome;
    out_.time_s = time;
    out_.bounces = static_cast<int>(contacts_.size());
    if (outcome == HopOutcome::escaped) {
      out_.rest.position = out_.rest.surface = where;
      out_.rest.facet = -1;
    } else {
      out_.rest = sim_.rest_point_near(where);
      if (sim_.options().check_arcs) {
        if (const auto c = sim_.scene().closest_point(out_.rest.position)) out_.deepest_m = std::min(out_.deepest_m, c->signed_distance);
      }
    }
    out_.contacts.resize(static_cast<Eigen::Index>(contacts_.size()), 3);
    out_.contact_facets.resize(contacts_.size());
    out_.contact_times.resize(contacts_.size());
    out_.impact_speeds.resize(contacts_.size());
    for (std::size_t k = 0; k < contacts_.size(); ++k) {
      out_.contacts.row(static_cast<Eigen::Index>(k)) = contacts_[k].point.transpose();
      out_.contact_facets[k] = contacts_[k].facet;
      out_.contact_times[k] = contacts_[k].time;
      out_.impact_speeds[k] = contacts_[k].impact_speed;
    }
    out_.path.resize(static_cast<Eigen::Index>(path_.size()), 4);
    for (std::size_t k = 0; k < path_.size(); ++k) out_.path.row(static_cast<Eigen::Index>(k)) = path_[k].transpose();
  }

  const HopSimulator& sim_;
  core::Rng& rng_;
  HopResult& out_;
  double gm_ = 1.0;
  std::vector<Contact> contacts_;
  std::vector<Eigen::Vector4d> path_;
};

}  // namespace

HopResult HopSimulator::hop(const RestPoint& start, double psi_deg, double speed, std::uint64_t seed, std::uint64_t index) const {
  core::Rng rng(seed, index);
  HopResult out;
  out.psi_deg = psi_deg + options_.sigma_psi_deg * rng.normal();
  out.elevation_deg = options_.elevation_deg + options_.sigma_elevation_deg * rng.normal();
  if (out.elevation_deg < 0.0) {  // tilted past the normal: the same direction, heading turned round
    out.elevation_deg = -out.elevation_deg;
    out.psi_deg += 180.0;
  }
  out.elevation_deg = std::min(out.elevation_deg, 89.9);
  out.speed_m_s = std::max(0.0, speed * (1.0 + options_.sigma_speed_rel * rng.normal()));
  const double gm_scale = std::clamp(1.0 + options_.gm_sigma_rel * rng.normal(), 0.5, 1.5);
  Flight(*this, rng, out).run(start, launch_velocity(start, out.psi_deg, out.elevation_deg, out.speed_m_s), gm_scale);
  return out;
}

HopResult HopSimulator::fly(const RestPoint& start, const Eigen::Vector3d& v0, std::uint64_t seed, std::uint64_t index) const {
  core::Rng rng(seed, index);
  HopResult out;
  out.speed_m_s = v0.norm();
  const LaunchFrame f = launch_frame(start);
  out.elevation_deg = std::acos(std::clamp(v0.normalized().dot(f.normal), -1.0, 1.0)) / kDeg;
  out.psi_deg = std::atan2(v0.dot(f.e2), v0.dot(f.e1)) / kDeg;
  Flight(*this, rng, out).run(start, v0, 1.0);
  return out;
}

namespace {

struct Field {
  const char* key;
  double HopOptions::*value;
};

// Every physical and numerical parameter a sample file records (the debug and recording switches
// are not physics and stay out).
constexpr Field kFields[] = {
    {"elevation_deg", &HopOptions::elevation_deg},
    {"normal_smoothing_m", &HopOptions::normal_smoothing_m},
    {"launch_height_m", &HopOptions::launch_height_m},
    {"sigma_psi_deg", &HopOptions::sigma_psi_deg},
    {"sigma_elevation_deg", &HopOptions::sigma_elevation_deg},
    {"sigma_speed_rel", &HopOptions::sigma_speed_rel},
    {"gm_sigma_rel", &HopOptions::gm_sigma_rel},
    {"restitution_normal_min", &HopOptions::restitution_normal_min},
    {"restitution_normal_max", &HopOptions::restitution_normal_max},
    {"restitution_tangent_min", &HopOptions::restitution_tangent_min},
    {"restitution_tangent_max", &HopOptions::restitution_tangent_max},
    {"friction_coefficient", &HopOptions::friction_coefficient},
    {"normal_tilt_sigma_deg", &HopOptions::normal_tilt_sigma_deg},
    {"min_outward_fraction", &HopOptions::min_outward_fraction},
    {"slide_speed_m_s", &HopOptions::slide_speed_m_s},
    {"rest_speed_m_s", &HopOptions::rest_speed_m_s},
    {"slide_step_m", &HopOptions::slide_step_m},
    {"escape_radius_m", &HopOptions::escape_radius_m},
    {"max_time_s", &HopOptions::max_time_s},
    {"sagitta_m", &HopOptions::sagitta_m},
    {"contact_tolerance_m", &HopOptions::contact_tolerance_m},
    {"relative_tolerance", &HopOptions::relative_tolerance},
    {"position_tolerance_m", &HopOptions::position_tolerance_m},
    {"velocity_tolerance_m_s", &HopOptions::velocity_tolerance_m_s},
};

}  // namespace

std::string describe(const HopOptions& o) {
  std::string s;
  char number[64];
  for (const Field& f : kFields) {
    std::snprintf(number, sizeof number, "%.17g", o.*f.value);
    s += std::string(f.key) + "=" + number + ";";
  }
  s += "max_bounces=" + std::to_string(o.max_bounces) + ";max_slide_steps=" + std::to_string(o.max_slide_steps);
  return s;
}

HopOptions parse_hop_options(const std::string& text, const std::string& source) {
  std::map<std::string, std::string> values;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = std::min(text.find(';', at), text.size());
    const std::string item = text.substr(at, end - at);
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) throw InputError(source, "hop physics: '" + item + "' is not key=value");
    values[item.substr(0, eq)] = item.substr(eq + 1);
    at = end + 1;
  }
  auto take = [&](const std::string& key) {
    const auto it = values.find(key);
    if (it == values.end()) throw InputError(source, "hop physics: no " + key + " recorded");
    std::string v = it->second;
    values.erase(it);
    return v;
  };
  auto number = [&](const std::string& key) {
    const std::string v = take(key);
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !std::isfinite(x)) throw InputError(source, "hop physics: " + key + "='" + v + "' is not a finite number");
    return x;
  };
  HopOptions o;
  for (const Field& f : kFields) o.*f.value = number(f.key);
  const double bounces = number("max_bounces"), slides = number("max_slide_steps");
  if (bounces != std::floor(bounces) || bounces < 1 || bounces > 1e9 || slides != std::floor(slides) || slides < 1 || slides > 1e9) {
    throw InputError(source, "hop physics: max_bounces and max_slide_steps must be positive integers");
  }
  o.max_bounces = static_cast<int>(bounces);
  o.max_slide_steps = static_cast<int>(slides);
  if (!values.empty()) throw InputError(source, "hop physics: unknown key " + values.begin()->first);
  try {
    checked(o);
  } catch (const InputError& e) {
    throw InputError(source, std::string("hop physics: ") + e.problem());
  }
  return o;
}

}  // namespace hopnav::dynamics
