#include "hopnav/dynamics/hop.hpp"

#include <algorithm>
#include <cmath>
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

  void run(const RestPoint& start, const Eigen::Vector3d& launch) {
    const HopOptions& o = sim_.options();
    // The launch direction is set from the smoothed normal; on a sharp edge it could point into
    // the start facet itself: like a rebound, it gets the missing outward component.
    Eigen::Vector3d v0 = launch;
    if (start.facet >= 0) {
      const mesh::TriMesh& m = sim_.scene().mesh();
      const Eigen::Vector3d a = m.vertices.row(m.faces(start.facet, 0)), b = m.vertices.row(m.faces(start.facet, 1)),
                            c = m.vertices.row(m.faces(start.facet, 2));
      const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
      const double floor = o.min_outward_fraction * v0.norm(), normal_part = v0.dot(n);
      if (normal_part < floor) v0 += (floor - normal_part) * n;
    }
    IntegratorOptions io;
    io.relative_tolerance = o.relative_tolerance;
    io.absolute_tolerances = {o.position_tolerance_m, o.position_tolerance_m, o.position_tolerance_m,
                              o.velocity_tolerance_m_s, o.velocity_tolerance_m_s, o.velocity_tolerance_m_s};
    const GravityField& field = sim_.field();
    const Rotation& spin = sim_.rotation();
    DormandPrince54<RotatingFrameMotion, 6> integrator(RotatingFrameMotion{field, spin}, io);
    State y;
    y.head<3>() = start.position;
    y.tail<3>() = v0;
    double t = 0.0;
    std::vector<Contact> contacts;
    std::vector<Eigen::Vector4d> path;
    if (o.record_path) path.emplace_back(0.0, y(0), y(1), y(2));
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
        if (o.record_path) path.emplace_back(integrator.t(), integrator.y()(0), integrator.y()(1), integrator.y()(2));
        const Eigen::Vector3d r = integrator.y().head<3>();
        if ((r - sim_.centre()).norm() > sim_.escape_radius()) {
          const Eigen::Vector3d v_inertial = integrator.y().tail<3>() + spin.omega.cross(r);
          if (0.5 * v_inertial.squaredNorm() - field.potential(r) > 0.0) {
            escaped = true;
            break;
          }
        }
      }
      if (!hit) {
        const State end = integrator.y();
        if (o.track_jacobi) out_.max_jacobi_drift = std::max(out_.max_jacobi_drift, std::abs(jacobi(end.head<3>(), end.tail<3>()) - j0) / std::abs(j0));
        finish(escaped ? HopOutcome::escaped : HopOutcome::timeout, integrator.t(), end.head<3>(), contacts, path);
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
      contacts.push_back(*hit);
      if (o.record_path) path.emplace_back(hit->time, hit->point(0), hit->point(1), hit->point(2));
      const Eigen::Vector3d v_out = rebound(at.tail<3>(), hit->normal);
      const int bounces = static_cast<int>(contacts.size());
      if (v_out.dot(hit->normal) < o.rest_speed_m_s || bounces >= o.max_bounces) {
        finish(HopOutcome::settled, hit->time, hit->point, contacts, path);
        return;
      }
      t = hit->time;
      y.head<3>() = hit->point + o.launch_height_m * hit->normal;
      y.tail<3>() = v_out;
    }
  }

 private:
  double jacobi(const Eigen::Vector3d& r, const Eigen::Vector3d& v) const {
    return sim_.rotation().jacobi(r, v, sim_.field().potential(r));
  }

  /// The first contact on the arc of the last accepted step, if any. The step's chord is split
  /// until the arc strays less than the sagitta tolerance from each piece; a hit piece is bisected
  /// on the dense-output arc until it is shorter than the contact tolerance.
  template <class Integrator>
  std::optional<Contact> search_step(const Integrator& integrator) {
    const HopOptions& o = sim_.options();
    const double t0 = integrator.t_prev(), t1 = integrator.t(), h = t1 - t0;
    const double accel = std::max(integrator.derivative().template tail<3>().norm(), 1e-12);
    const double sagitta = accel * h * h / 8.0;
    // Every point of the arc lies within the chord's length plus twice its sagitta of the step's
    // start: where the clearance grid guarantees more room than that, no segment query is needed.
    const double reach = (integrator.y().template head<3>() - integrator.y_prev().template head<3>()).norm() + 2.0 * sagitta;
    if (sim_.clearance().lower_bound(integrator.y_prev().template head<3>()) > reach) {
      ++out_.clear_steps;
      return std::nullopt;
    }
    const double split = std::ceil(std::sqrt(sagitta / o.sagitta_m));  // NaN-safe below: clamp in double first
    const int pieces = std::isfinite(split) ? static_cast<int>(std::clamp(split, 1.0, 256.0)) : 256;
    double ta = t0;
    Eigen::Vector3d qa = integrator.y_prev().template head<3>();
    for (int k = 1; k <= pieces; ++k) {
      const double tb = k == pieces ? t1 : t0 + h * k / pieces;
      const Eigen::Vector3d qb = k == pieces ? Eigen::Vector3d(integrator.y().template head<3>())
                                             : Eigen::Vector3d(integrator.dense(tb).template head<3>());
      ++out_.segment_queries;
      if (auto hit = sim_.scene().first_hit(qa, qb)) {
        double lo = ta, hi = tb;
        Eigen::Vector3d qlo = qa, qhi = qb;
        raycast::SegmentHit best = *hit;
        while ((qhi - qlo).norm() > o.contact_tolerance_m) {
          const double tm = 0.5 * (lo + hi);
          const Eigen::Vector3d qm = integrator.dense(tm).template head<3>();
          ++out_.segment_queries;
          if (auto first = sim_.scene().first_hit(qlo, qm)) {
            hi = tm;
            qhi = qm;
            best = *first;
            continue;
          }
          ++out_.segment_queries;
          auto second = sim_.scene().first_hit(qm, qhi);
          if (!second) break;  // the arc grazes: keep the chord's hit
          lo = tm;
          qlo = qm;
          best = *second;
        }
        // Time along the final piece from the hit's fraction of it.
        const double frac = (best.point - qlo).norm() / std::max((qhi - qlo).norm(), 1e-300);
        return Contact{lo + std::clamp(frac, 0.0, 1.0) * (hi - lo), best.point, best.normal, best.face};
      }
      ta = tb;
      qa = qb;
    }
    return std::nullopt;
  }

  /// Restitution with a randomly tilted contact normal; the result always leaves the facet.
  Eigen::Vector3d rebound(const Eigen::Vector3d& v, const Eigen::Vector3d& facet_normal) {
    const HopOptions& o = sim_.options();
    // Tangent basis of the facet for the tilt.
    const Eigen::Vector3d helper = std::abs(facet_normal(0)) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    const Eigen::Vector3d t1 = facet_normal.cross(helper).normalized(), t2 = facet_normal.cross(t1);
    const double sigma = std::tan(o.normal_tilt_sigma_deg * kDeg);
    Eigen::Vector3d n = (facet_normal + sigma * (rng_.normal() * t1 + rng_.normal() * t2)).normalized();
    if (v.dot(n) >= 0.0) n = facet_normal;  // not approaching the tilted plane: no tilt
    const double en = rng_.uniform(o.restitution_normal_min, o.restitution_normal_max);
    const double et = rng_.uniform(o.restitution_tangent_min, o.restitution_tangent_max);
    const Eigen::Vector3d vn = v.dot(n) * n, vt = v - vn;
    Eigen::Vector3d out = -en * vn + et * vt;
    const double floor = o.min_outward_fraction * out.norm();
    const double normal_part = out.dot(facet_normal);
    if (normal_part < floor) out += (floor - normal_part) * facet_normal;
    return out;
  }

  void finish(HopOutcome outcome, double time, const Eigen::Vector3d& where, const std::vector<Contact>& contacts, const std::vector<Eigen::Vector4d>& path) {
    out_.outcome = outcome;
    out_.time_s = time;
    out_.bounces = static_cast<int>(contacts.size());
    if (outcome == HopOutcome::settled) {
      out_.rest = sim_.rest_point_near(where);
    } else {
      out_.rest.position = out_.rest.surface = where;
      out_.rest.facet = -1;
    }
    out_.contacts.resize(static_cast<Eigen::Index>(contacts.size()), 3);
    out_.contact_facets.resize(contacts.size());
    out_.contact_times.resize(contacts.size());
    out_.impact_speeds.resize(contacts.size());
    for (std::size_t k = 0; k < contacts.size(); ++k) {
      out_.contacts.row(static_cast<Eigen::Index>(k)) = contacts[k].point.transpose();
      out_.contact_facets[k] = contacts[k].facet;
      out_.contact_times[k] = contacts[k].time;
      out_.impact_speeds[k] = contacts[k].impact_speed;
    }
    out_.path.resize(static_cast<Eigen::Index>(path.size()), 4);
    for (std::size_t k = 0; k < path.size(); ++k) out_.path.row(static_cast<Eigen::Index>(k)) = path[k].transpose();
  }

  const HopSimulator& sim_;
  core::Rng& rng_;
  HopResult& out_;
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
  Flight(*this, rng, out).run(start, launch_velocity(start, out.psi_deg, out.elevation_deg, out.speed_m_s));
  return out;
}

HopResult HopSimulator::fly(const RestPoint& start, const Eigen::Vector3d& v0, std::uint64_t seed, std::uint64_t index) const {
  core::Rng rng(seed, index);
  HopResult out;
  out.speed_m_s = v0.norm();
  const LaunchFrame f = launch_frame(start);
  out.elevation_deg = std::acos(std::clamp(v0.normalized().dot(f.normal), -1.0, 1.0)) / kDeg;
  out.psi_deg = std::atan2(v0.dot(f.e2), v0.dot(f.e1)) / kDeg;
  Flight(*this, rng, out).run(start, v0);
  return out;
}

}  // namespace hopnav::dynamics
