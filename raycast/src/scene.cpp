// The only file that sees Embree.
#include "hopnav/raycast/scene.hpp"

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>

#include <embree3/rtcore.h>
#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_map>

#include "hopnav/core/error.hpp"

namespace hopnav::raycast {

using Eigen::Vector3d;

Vector3d closest_point_on_triangle(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c,
                                   Vector3d& w, int& feature) {
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) {
    w = {1, 0, 0};
    feature = 0;
    return a;
  }
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) {
    w = {0, 1, 0};
    feature = 1;
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double v = d1 / (d1 - d3);
    w = {1 - v, v, 0};
    feature = 3;
    return a + v * ab;
  }
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) {
    w = {0, 0, 1};
    feature = 2;
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double t = d2 / (d2 - d6);
    w = {1 - t, 0, t};
    feature = 5;
    return a + t * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const double t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    w = {0, 1 - t, t};
    feature = 4;
    return b + t * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, t = vc * denom;
  w = {1 - v - t, v, t};
  feature = 6;
  return a + v * ab + t * ac;
}

struct Scene::Impl {
  mesh::TriMesh mesh;
  std::vector<float> vertices;   // padded float3 copy for Embree
  std::vector<unsigned> indices;
  std::vector<Vector3d> face_normal;        // unit outward
  std::vector<Vector3d> vertex_pseudo;      // angle-weighted
  std::vector<Vector3d> edge_pseudo;        // 3 per face: edges (v0v1, v1v2, v2v0)
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::string error;
  double float_margin = 0.0;  // [m] a few float steps at the mesh's largest coordinate
  double exact_tolerance = 0.0;  // [m] double rounding at the same size: 1e-12 of the largest coordinate

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }

  [[nodiscard]] Vector3d vertex(std::int32_t f, int k) const {
    return mesh.vertices.row(mesh.faces(f, k)).transpose();
  }
};

namespace {

void on_embree_error(void* user, RTCError code, const char* message) {
  auto* impl = static_cast<Scene::Impl*>(user);
  if (impl->error.empty()) impl->error = "Embree error " + std::to_string(static_cast<int>(code)) + ": " + (message ? message : "");
}

struct ClosestQuery {
  const Scene::Impl* impl;
  Vector3d p;
  double best;
  std::int32_t face = -1;
  int feature = -1;
  Vector3d point = Vector3d::Zero();
  Vector3d bary = Vector3d::Zero();
};

bool closest_callback(RTCPointQueryFunctionArguments* args) {
  auto* q = static_cast<ClosestQuery*>(args->userPtr);
  const auto f = static_cast<std::int32_t>(args->primID);
  Vector3d w;
  int feature = 0;
  const Vector3d c = closest_point_on_triangle(q->p, q->impl->vertex(f, 0), q->impl->vertex(f, 1), q->impl->vertex(f, 2), w, feature);
  const double d = (c - q->p).norm();
  if (d < q->best || (d == q->best && f < q->face)) {  // ties (a shared edge or vertex) to the lower index
    q->best = d;
    q->face = f;
    q->feature = feature;
    q->point = c;
    q->bary = w;
    // Shrunk only to the best distance plus the float margin: Embree's float boxes and query point
    // must not cull a face that is nearer in double.
    args->query->radius = static_cast<float>(d + q->impl->float_margin);
    return true;
  }
  return false;
}

struct WithinQuery {
  const Scene::Impl* impl;
  Vector3d p;
  double radius;
  std::vector<std::int32_t>* out;
};

bool within_callback(RTCPointQueryFunctionArguments* args) {
  auto* q = static_cast<WithinQuery*>(args->userPtr);
  const auto f = static_cast<std::int32_t>(args->primID);
  Vector3d w;
  int feature = 0;
  const Vector3d c = closest_point_on_triangle(q->p, q->impl->vertex(f, 0), q->impl->vertex(f, 1), q->impl->vertex(f, 2), w, feature);
  if ((c - q->p).norm() <= q->radius) q->out->push_back(f);
  return false;
}

}  // namespace

namespace {

std::atomic<std::uint64_t> g_scene_builds{0};
std::mutex g_build_log_mutex;
std::map<std::string, int>& build_log() {
  static std::map<std::string, int> log;
  return log;
}
bool build_log_enabled() {
  static const bool on = [] {
    const char* v = std::getenv("HOPNAV_DEBUG_SCENE_BUILDS");
    return v && *v && std::string(v) != "0";
  }();
  return on;
}

void record_scene_build(const mesh::TriMesh& mesh) {
  g_scene_builds.fetch_add(1, std::memory_order_relaxed);
  if (!build_log_enabled()) return;
  const std::string digest = mesh::mesh_digest(mesh);  // only when asked: hashing costs ~1 ms per 50k faces
  const std::lock_guard lock(g_build_log_mutex);
  ++build_log()[digest];
}

}  // namespace

std::uint64_t Scene::builds() { return g_scene_builds.load(std::memory_order_relaxed); }

std::map<std::string, int> Scene::builds_by_mesh() {
  const std::lock_guard lock(g_build_log_mutex);
  return build_log();
}

Scene::Scene(const mesh::TriMesh& mesh) : impl_(std::make_unique<Impl>()) {
  if (mesh.num_faces() == 0) throw InputError("", "cannot build a ray-casting scene of an empty mesh");
  Impl& s = *impl_;
  s.mesh = mesh;
  record_scene_build(mesh);
  const auto nv = static_cast<std::size_t>(mesh.num_vertices());
  const auto nf = static_cast<std::size_t>(mesh.num_faces());
  s.vertices.resize(3 * nv + 4, 0.0f);  // Embree reads 16 bytes past the last vertex
  for (std::size_t i = 0; i < nv; ++i) {
    for (int c = 0; c < 3; ++c) s.vertices[3 * i + static_cast<std::size_t>(c)] = static_cast<float>(mesh.vertices(static_cast<Eigen::Index>(i), c));
  }
  s.indices.resize(3 * nf);
  for (std::size_t f = 0; f < nf; ++f) {
    for (int c = 0; c < 3; ++c) s.indices[3 * f + static_cast<std::size_t>(c)] = static_cast<unsigned>(mesh.faces(static_cast<Eigen::Index>(f), c));
  }

  // Embree rounds coordinates to float: one float step at the largest coordinate is at most
  // max|x|·2^-23; eight of them bound the rounding of a ray and a triangle together.
  s.float_margin = 8.0 * std::ldexp(std::max(mesh.vertices.cwiseAbs().maxCoeff(), 1e-30), -23);
  s.exact_tolerance = 1e-12 * std::max(mesh.vertices.cwiseAbs().maxCoeff(), 1e-30);

  // Pseudo-normals for inside/outside signs (Bærentzen & Aanæs 2005).
  s.face_normal.resize(nf);
  s.vertex_pseudo.assign(nv, Vector3d::Zero());
  std::unordered_map<std::uint64_t, std::vector<std::pair<std::size_t, int>>> edges;
  edges.reserve(3 * nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const auto fi = static_cast<std::int32_t>(f);
    const Vector3d a = s.vertex(fi, 0), b = s.vertex(fi, 1), c = s.vertex(fi, 2);
    const Vector3d n = (b - a).cross(c - a);
    s.face_normal[f] = n.norm() > 0.0 ? Vector3d(n.normalized()) : Vector3d::Zero();
    const Vector3d p[3] = {a, b, c};
    for (int k = 0; k < 3; ++k) {
      const Vector3d e1 = (p[(k + 1) % 3] - p[k]).normalized(), e2 = (p[(k + 2) % 3] - p[k]).normalized();
      const double angle = std::acos(std::clamp(e1.dot(e2), -1.0, 1.0));
      s.vertex_pseudo[static_cast<std::size_t>(mesh.faces(fi, k))] += angle * s.face_normal[f];
      const auto u = static_cast<std::uint64_t>(std::min(mesh.faces(fi, k), mesh.faces(fi, (k + 1) % 3)));
      const auto v = static_cast<std::uint64_t>(std::max(mesh.faces(fi, k), mesh.faces(fi, (k + 1) % 3)));
      edges[(u << 32) | v].emplace_back(f, k);
    }
  }
  s.edge_pseudo.assign(3 * nf, Vector3d::Zero());
  for (const auto& [key, uses] : edges) {
    Vector3d sum = Vector3d::Zero();
    for (const auto& [f, k] : uses) sum += s.face_normal[f];
    for (const auto& [f, k] : uses) s.edge_pseudo[3 * f + static_cast<std::size_t>(k)] = sum;
  }

  // Default configuration: with TBB tasking, a "threads=N" setting would cap every TBB loop in the
  // process (Embree installs a global limit), so it must not be set.
  s.device = rtcNewDevice(nullptr);
  if (!s.device) throw InternalError("Embree: cannot create a device");
  rtcSetDeviceErrorFunction(s.device, on_embree_error, &s);
  s.scene = rtcNewScene(s.device);
  rtcSetSceneFlags(s.scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(s.scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geometry = rtcNewGeometry(s.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, s.vertices.data(), 0,
                             3 * sizeof(float), nv);
  rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, s.indices.data(), 0,
                             3 * sizeof(unsigned), nf);
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(s.scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(s.scene);
  if (!s.error.empty()) throw InternalError(s.error);
}

Scene::~Scene() = default;
Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;

const mesh::TriMesh& Scene::mesh() const { return impl_->mesh; }

std::optional<SegmentHit> Scene::first_hit(const Vector3d& from, const Vector3d& to) const {
  const Vector3d d = to - from;
  const double length = d.norm();
  if (!(length > 0.0)) return std::nullopt;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh{};
  rh.ray.org_x = static_cast<float>(from(0));
  rh.ray.org_y = static_cast<float>(from(1));
  rh.ray.org_z = static_cast<float>(from(2));
  rh.ray.dir_x = static_cast<float>(d(0) / length);
  rh.ray.dir_y = static_cast<float>(d(1) / length);
  rh.ray.dir_z = static_cast<float>(d(2) / length);
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = static_cast<float>(length);
  rh.ray.mask = 0xffffffffu;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  SegmentHit hit;
  hit.face = static_cast<std::int32_t>(rh.hit.primID);
  hit.normal = impl_->face_normal[static_cast<std::size_t>(hit.face)];
  // Refine in double precision on the face Embree found (Möller–Trumbore on the segment's line).
  const Vector3d a = impl_->vertex(hit.face, 0), b = impl_->vertex(hit.face, 1), c = impl_->vertex(hit.face, 2);
  const Vector3d e1 = b - a, e2 = c - a, pv = d.cross(e2);
  const double det = e1.dot(pv);
  double t = static_cast<double>(rh.ray.tfar) / length, u = rh.hit.u, v = rh.hit.v;
  if (std::abs(det) > 1e-30) {
    const Vector3d tv = from - a, qv = tv.cross(e1);
    const double tt = e2.dot(qv) / det;
    const double uu = tv.dot(pv) / det, vv = d.dot(qv) / det;
    if (std::abs(tt - t) * length < 1e-3) {  // agrees with the float hit: take the double values
      t = tt;
      u = uu;
      v = vv;
    }
  }
  hit.t = std::clamp(t, 0.0, 1.0);
  hit.u = std::clamp(u, 0.0, 1.0);
  hit.v = std::clamp(v, 0.0, 1.0 - hit.u);
  hit.point = a + hit.u * e1 + hit.v * e2;
  return hit;
}

namespace {

/// Where segment from → to enters face f from outside in double precision: the crossing of its
/// plane from the outer side (d(from) ≥ 0 ≥ d(to), not both 0), within `tolerance` of the triangle.
std::optional<SegmentHit> entry_of(const Scene::Impl& impl, std::int32_t f, const Vector3d& from, const Vector3d& to, double tolerance) {
  const Vector3d& n = impl.face_normal[static_cast<std::size_t>(f)];
  const Vector3d a = impl.vertex(f, 0);
  const double d0 = n.dot(from - a), d1 = n.dot(to - a);
  if (!(d0 >= 0.0 && d1 <= 0.0 && d0 > d1)) return std::nullopt;
  const double s = d0 / (d0 - d1);
  const Vector3d x = from + s * (to - from);
  Vector3d w;
  int feature = 0;
  const Vector3d on = closest_point_on_triangle(x, a, impl.vertex(f, 1), impl.vertex(f, 2), w, feature);
  if ((on - x).norm() > tolerance) return std::nullopt;
  SegmentHit hit;
  hit.t = s;
  hit.point = on;
  hit.normal = n;
  hit.face = f;
  hit.u = w(1);
  hit.v = w(2);
  return hit;
}

}  // namespace

std::optional<SegmentHit> Scene::first_entry(const Vector3d& from, const Vector3d& to) const {
  const double length = (to - from).norm();
  if (!(length > 0.0)) return std::nullopt;
  // Candidates are every face within half the length (plus the float margin) of the midpoint, from
  // Embree's BVH; each is tested in double. Not a float ray: Embree's float triangles can sit a
  // float step off the true ones (4 mm at Kleopatra's 110 km), enough for a ray that grazes a face
  // to miss it.
  std::vector<std::int32_t> near;
  faces_within(0.5 * (from + to), 0.5 * length + impl_->float_margin, near);
  // The float margin only widens the culling; the decision is exact up to double rounding (a
  // crossing on an edge shared by two faces is inside one of them). Ties go to the lower face index,
  // whatever order the BVH returned the faces in.
  std::optional<SegmentHit> best;
  for (const std::int32_t f : near) {
    if (auto hit = entry_of(*impl_, f, from, to, impl_->exact_tolerance);
        hit && (!best || hit->t < best->t || (hit->t == best->t && hit->face < best->face))) {
      best = hit;
    }
  }
  return best;
}

double Scene::float_margin() const { return impl_->float_margin; }

bool Scene::any_hit(const Vector3d& from, const Vector3d& to) const {
  const Vector3d d = to - from;
  const double length = d.norm();
  if (!(length > 0.0)) return false;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray{};
  ray.org_x = static_cast<float>(from(0));
  ray.org_y = static_cast<float>(from(1));
  ray.org_z = static_cast<float>(from(2));
  ray.dir_x = static_cast<float>(d(0) / length);
  ray.dir_y = static_cast<float>(d(1) / length);
  ray.dir_z = static_cast<float>(d(2) / length);
  ray.tnear = 0.0f;
  ray.tfar = static_cast<float>(length);
  ray.mask = 0xffffffffu;
  rtcOccluded1(impl_->scene, &context, &ray);
  return ray.tfar < 0.0f;  // Embree sets tfar = -inf on a hit
}

std::optional<SurfacePoint> Scene::closest_point(const Vector3d& p, double max_distance) const {
  ClosestQuery q{impl_.get(), p, max_distance};
  RTCPointQuery query{};
  query.x = static_cast<float>(p(0));
  query.y = static_cast<float>(p(1));
  query.z = static_cast<float>(p(2));
  query.time = 0.0f;
  query.radius = std::isfinite(max_distance) ? static_cast<float>(max_distance) : std::numeric_limits<float>::infinity();
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(impl_->scene, &query, &context, closest_callback, &q);
  if (q.face < 0) return std::nullopt;
  SurfacePoint out;
  out.point = q.point;
  out.face = q.face;
  out.distance = q.best;
  out.barycentric = q.bary;
  const auto f = static_cast<std::size_t>(q.face);
  Vector3d pseudo;
  if (q.feature == 6) {
    pseudo = impl_->face_normal[f];
  } else if (q.feature >= 3) {
    pseudo = impl_->edge_pseudo[3 * f + static_cast<std::size_t>(q.feature == 3 ? 0 : q.feature == 4 ? 1 : 2)];
  } else {
    pseudo = impl_->vertex_pseudo[static_cast<std::size_t>(impl_->mesh.faces(q.face, q.feature))];
  }
  out.signed_distance = (p - q.point).dot(pseudo) < 0.0 ? -q.best : q.best;
  return out;
}

void Scene::faces_within(const Vector3d& p, double radius, std::vector<std::int32_t>& out) const {
  WithinQuery q{impl_.get(), p, radius, &out};
  RTCPointQuery query{};
  query.x = static_cast<float>(p(0));
  query.y = static_cast<float>(p(1));
  query.z = static_cast<float>(p(2));
  // Culled in float: widened by the float margin so no face within `radius` in double is lost.
  query.radius = static_cast<float>(radius + impl_->float_margin) * (1.0f + 1e-6f) + 1e-6f;
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(impl_->scene, &query, &context, within_callback, &q);
}

void Scene::first_hits(const Points3& from, const Points3& to, Eigen::VectorXd& t, Eigen::VectorXi& face, Points3& point,
                       Points3& normal) const {
  const Eigen::Index n = from.rows();
  if (to.rows() != n) throw InputError("", "first_hits: segment start and end counts differ");
  t.resize(n);
  face.resize(n);
  point.resize(n, 3);
  normal.resize(n, 3);
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, n, 256), [&](const tbb::blocked_range<Eigen::Index>& r) {
    for (Eigen::Index i = r.begin(); i < r.end(); ++i) {
      const auto hit = first_hit(from.row(i).transpose(), to.row(i).transpose());
      t(i) = hit ? hit->t : -1.0;
      face(i) = hit ? hit->face : -1;
      point.row(i) = hit ? Eigen::RowVector3d(hit->point.transpose()) : Eigen::RowVector3d::Zero();
      normal.row(i) = hit ? Eigen::RowVector3d(hit->normal.transpose()) : Eigen::RowVector3d::Zero();
    }
  });
}

void Scene::closest_points(const Points3& p, Points3& point, Eigen::VectorXd& signed_distance, Eigen::VectorXi& face) const {
  const Eigen::Index n = p.rows();
  point.resize(n, 3);
  signed_distance.resize(n);
  face.resize(n);
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, n, 256), [&](const tbb::blocked_range<Eigen::Index>& r) {
    for (Eigen::Index i = r.begin(); i < r.end(); ++i) {
      const auto c = closest_point(p.row(i).transpose());
      point.row(i) = c->point.transpose();
      signed_distance(i) = c->signed_distance;
      face(i) = c->face;
    }
  });
}

}  // namespace hopnav::raycast
