#include "hopnav/dynamics/polyhedral_gravity.hpp"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cstdlib>
#include <string>
#include <cmath>
#include <numbers>

#include "gravity_kernel.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/mesh/mass_properties.hpp"
#include "hopnav/mesh/validate.hpp"

namespace hopnav::dynamics {

namespace {

struct HalfEdge {
  std::uint64_t key;
  std::int32_t face;
  std::int32_t from;
};

}  // namespace

PolyhedralGravity::PolyhedralGravity(const mesh::TriMesh& mesh, double density, double G)
    : mesh_(mesh), density_(density), G_(G) {
  if (!(density > 0.0) || !std::isfinite(density)) throw InputError("--density", "must be a positive number of kg/m^3");
  if (!(G > 0.0) || !std::isfinite(G)) throw InputError("--G", "must be positive");
  mesh::ValidationOptions check;
  check.check_self_intersections = false;
  const mesh::MeshReport report = mesh::validate_mesh(mesh, check);
  if (!report.outward() || report.components != 1 || report.degenerate_faces > 0) {
    const auto problems = report.problems();
    throw InputError("", "the gravity model needs one closed, manifold, outward body: " +
                             (problems.empty() ? std::string("not outward") : problems.front()));
  }
  const mesh::MassProperties mp = mesh::mass_properties(mesh, density);
  volume_ = mp.volume_m3;
  centroid_ = mp.centroid_m;

  const auto nv = static_cast<std::size_t>(mesh.num_vertices());
  const auto nf = static_cast<std::size_t>(mesh.num_faces());
  vx_.resize(nv);
  vy_.resize(nv);
  vz_.resize(nv);
  for (std::size_t i = 0; i < nv; ++i) {
    vx_[i] = mesh.vertices(static_cast<Eigen::Index>(i), 0);
    vy_[i] = mesh.vertices(static_cast<Eigen::Index>(i), 1);
    vz_[i] = mesh.vertices(static_cast<Eigen::Index>(i), 2);
  }
  for (auto& f : face_v_) f.resize(nf);
  nx_.resize(nf);
  ny_.resize(nf);
  nz_.resize(nf);
  std::vector<Eigen::Vector3d> normals(nf);
  edge_normals_.resize(nf);
  std::vector<HalfEdge> half_edges;
  half_edges.reserve(3 * nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const auto fi = static_cast<Eigen::Index>(f);
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(fi, 0)).transpose();
    const Eigen::Vector3d b = mesh.vertices.row(mesh.faces(fi, 1)).transpose();
    const Eigen::Vector3d c = mesh.vertices.row(mesh.faces(fi, 2)).transpose();
    normals[f] = (b - a).cross(c - a).normalized();
    nx_[f] = normals[f](0);
    ny_[f] = normals[f](1);
    nz_[f] = normals[f](2);
    const Eigen::Vector3d corner[3] = {a, b, c};
    for (int k = 0; k < 3; ++k) {
      edge_normals_[f].row(k) = (corner[(k + 1) % 3] - corner[k]).normalized().cross(normals[f]).transpose();
      face_v_[k][f] = mesh.faces(fi, k);
      const std::int32_t p = mesh.faces(fi, k), q = mesh.faces(fi, (k + 1) % 3);
      const auto lo = static_cast<std::uint64_t>(std::min(p, q)), hi = static_cast<std::uint64_t>(std::max(p, q));
      half_edges.push_back({(lo << 32) | hi, static_cast<std::int32_t>(f), p});
    }
  }
  std::sort(half_edges.begin(), half_edges.end(),
            [](const HalfEdge& x, const HalfEdge& y) { return x.key < y.key; });
  auto kernel = std::make_shared<detail::KernelData>();
  detail::KernelData& kd = *kernel;
  for (std::size_t k = 0; k + 1 < half_edges.size(); k += 2) {
    const HalfEdge& h1 = half_edges[k];
    const HalfEdge& h2 = half_edges[k + 1];
    const auto i = static_cast<std::int32_t>(h1.key >> 32), j = static_cast<std::int32_t>(h1.key & 0xffffffffULL);
    const Eigen::Vector3d pi = mesh.vertices.row(i).transpose(), pj = mesh.vertices.row(j).transpose();
    Eigen::Matrix3d E = Eigen::Matrix3d::Zero();
    for (const HalfEdge* h : {&h1, &h2}) {
      // Each face traverses the edge in its own counter-clockwise direction; the outward edge
      // normal in the face's plane is (direction × face normal).
      const Eigen::Vector3d from = h->from == i ? pi : pj;
      const Eigen::Vector3d to = h->from == i ? pj : pi;
      const Eigen::Vector3d& n = normals[static_cast<std::size_t>(h->face)];
      const Eigen::Vector3d edge_normal = (to - from).normalized().cross(n);
      E += n * edge_normal.transpose();
    }
    E = 0.5 * (E + E.transpose());
    for (int c = 0; c < 3; ++c) {
      kd.p[c].push_back(pi(c));
      kd.q[c].push_back(pj(c));
    }
    kd.length.push_back((pj - pi).norm());
    kd.e[0].push_back(E(0, 0));
    kd.e[1].push_back(E(1, 1));
    kd.e[2].push_back(E(2, 2));
    kd.e[3].push_back(E(0, 1));
    kd.e[4].push_back(E(0, 2));
    kd.e[5].push_back(E(1, 2));
  }
  num_edges_ = kd.length.size();
  for (std::size_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const auto v = static_cast<std::size_t>(face_v_[k][f]);
      kd.v[3 * k + 0].push_back(vx_[v]);
      kd.v[3 * k + 1].push_back(vy_[v]);
      kd.v[3 * k + 2].push_back(vz_[v]);
    }
    kd.n[0].push_back(nx_[f]);
    kd.n[1].push_back(ny_[f]);
    kd.n[2].push_back(nz_[f]);
  }
  // Pad to a multiple of eight (the widest kernel's step) with entries that contribute exactly zero.
  while (kd.length.size() % 8 != 0) {
    for (int c = 0; c < 3; ++c) {
      kd.p[c].push_back(0.0);
      kd.q[c].push_back(0.0);
    }
    kd.length.push_back(0.0);
    for (auto& e : kd.e) e.push_back(0.0);
  }
  while (kd.n[0].size() % 8 != 0) {
    for (auto& v : kd.v) v.push_back(0.0);
    for (auto& n : kd.n) n.push_back(0.0);
  }
  kd.edges = kd.length.size();
  kd.faces = kd.n[0].size();
  kernel_ = std::move(kernel);
}

namespace {

enum class Kernel { scalar, avx2, avx512 };

/// The widest kernel the CPU runs, unless HOPNAV_KERNEL=scalar|avx2|avx512 (or the older
/// HOPNAV_SCALAR_KERNEL=1) asks for a narrower one; chosen once per process.
Kernel chosen_kernel() {
  static const Kernel kernel = [] {
    Kernel best = detail::avx512_available() ? Kernel::avx512 : detail::avx2_available() ? Kernel::avx2 : Kernel::scalar;
    const char* legacy = std::getenv("HOPNAV_SCALAR_KERNEL");
    if (legacy && std::string(legacy) == "1") return Kernel::scalar;
    const char* env = std::getenv("HOPNAV_KERNEL");
    const std::string want = env ? env : "";
    if (want == "scalar") return Kernel::scalar;
    if (want == "avx2" && detail::avx2_available()) return Kernel::avx2;
    return best;
  }();
  return kernel;
}

}  // namespace

const char* PolyhedralGravity::kernel_name() {
  switch (chosen_kernel()) {
    case Kernel::avx512: return "avx512";
    case Kernel::avx2: return "avx2";
    case Kernel::scalar: break;
  }
  return "scalar";
}

namespace {

/// The field from a kernel's sums (Gρ = `gr`): U = ½Gρ (Σ_e L r·E r − Σ_f ω h²),
/// g = Gρ (−Σ_e L E r + Σ_f ω h n), ∇∇U = Gρ (Σ_e L E − Σ_f ω n nᵀ) (only when `tensor`: the sums
/// are set then), ∇²U = −Gρ Σ_f ω.
GravitySample field_from_sums(const double* s, double gr, bool tensor) {
  GravitySample f;
  f.potential = 0.5 * gr * (s[0] - s[4]);
  f.acceleration = gr * Eigen::Vector3d(-s[1] + s[5], -s[2] + s[6], -s[3] + s[7]);
  f.laplacian = -gr * s[8];
  if (tensor) {
    Eigen::Matrix3d t;
    t << s[9] - s[15], s[12] - s[18], s[13] - s[19],  //
        s[12] - s[18], s[10] - s[16], s[14] - s[20],  //
        s[13] - s[19], s[14] - s[20], s[11] - s[17];
    f.gradient = gr * t;
  }
  return f;
}

}  // namespace

template <bool kGradient>
void PolyhedralGravity::accumulate(const Eigen::Vector3d& x, double& potential, Eigen::Vector3d& acceleration,
                                   Eigen::Matrix3d* gradient, double* omega_sum) const {
  detail::KernelSums sums;
  const double point[3] = {x(0), x(1), x(2)};
  switch (chosen_kernel()) {
    case Kernel::avx512: detail::kernel_avx512(*kernel_, point, kGradient, sums); break;
    case Kernel::avx2: detail::kernel_avx2(*kernel_, point, kGradient, sums); break;
    case Kernel::scalar: detail::kernel_scalar(*kernel_, point, kGradient, sums); break;
  }
  const GravitySample f = field_from_sums(sums, G_ * density_, kGradient);
  potential = f.potential;
  acceleration = f.acceleration;
  if (omega_sum) *omega_sum = sums[8];
  if constexpr (kGradient) *gradient = f.gradient;
}

void PolyhedralGravity::face_potentials(const Eigen::Vector3d& x, const std::int32_t* faces, std::size_t count,
                                        double& potential, Eigen::Vector3d& gradient) const {
  face_potentials(x, face_patch(faces, count), potential, gradient);
}

PolyhedralGravity::FacePatch PolyhedralGravity::face_patch(const std::int32_t* faces, std::size_t count) const {
  FacePatch patch;
  patch.faces = (count + 7) / 8 * 8;
  patch.values.assign(static_cast<std::size_t>(detail::kPatchArrays) * patch.faces, 0.0);
  auto at = [&](int a, std::size_t q) -> double& { return patch.values[static_cast<std::size_t>(a) * patch.faces + q]; };
  for (std::size_t q = 0; q < count; ++q) {
    const auto f = static_cast<std::size_t>(faces[q]);
    if (f >= num_faces()) throw Error("face_patch: face index out of range");
    Eigen::Vector3d v[3];
    for (int k = 0; k < 3; ++k) {
      const auto i = static_cast<std::size_t>(face_v_[k][f]);
      v[k] = Eigen::Vector3d(vx_[i], vy_[i], vz_[i]);
      for (int c = 0; c < 3; ++c) at(3 * k + c, q) = v[k](c);
    }
    at(9, q) = nx_[f];
    at(10, q) = ny_[f];
    at(11, q) = nz_[f];
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) at(12 + 3 * k + c, q) = edge_normals_[f](k, c);
      at(21 + k, q) = (v[(k + 1) % 3] - v[k]).norm();
    }
  }
  return patch;
}

void PolyhedralGravity::face_potentials(const Eigen::Vector3d& x, const FacePatch& patch, double& potential,
                                        Eigen::Vector3d& gradient) const {
  double sums[4];
  const double point[3] = {x(0), x(1), x(2)};
  if (chosen_kernel() == Kernel::avx512) {
    detail::patch_avx512(patch.values.data(), patch.faces, point, sums);
  } else {
    detail::patch_scalar(patch.values.data(), patch.faces, point, sums);
  }
  const double half = 0.5 * G_ * density_;
  potential = half * sums[0];
  gradient = half * Eigen::Vector3d(sums[1], sums[2], sums[3]);
}

void PolyhedralGravity::potential_acceleration(const Eigen::Vector3d& x, double& potential,
                                               Eigen::Vector3d& acceleration) const {
  accumulate<false>(x, potential, acceleration, nullptr, nullptr);
}

GravitySample PolyhedralGravity::evaluate(const Eigen::Vector3d& x) const {
  GravitySample s;
  double omega = 0.0;
  accumulate<true>(x, s.potential, s.acceleration, &s.gradient, &omega);
  s.laplacian = -G_ * density_ * omega;
  return s;
}

void PolyhedralGravity::evaluate_many(const Eigen::Vector3d* points, std::size_t count, GravitySample* out) const {
  if (chosen_kernel() != Kernel::avx512) {
    for (std::size_t q = 0; q < count; ++q) out[q] = evaluate(points[q]);
    return;
  }
  std::vector<double> x(3 * count);
  for (std::size_t q = 0; q < count; ++q) {
    for (int c = 0; c < 3; ++c) x[3 * q + static_cast<std::size_t>(c)] = points[q](c);
  }
  std::vector<detail::KernelSums> sums(count);
  detail::kernel_avx512_many(*kernel_, x.data(), count, true, sums.data());
  for (std::size_t q = 0; q < count; ++q) out[q] = field_from_sums(sums[q], G_ * density_, true);
}

double PolyhedralGravity::solid_angle(const Eigen::Vector3d& x) const {
  double u = 0.0, omega = 0.0;
  Eigen::Vector3d g;
  accumulate<false>(x, u, g, nullptr, &omega);
  return omega;
}

void PolyhedralGravity::evaluate_batch(const Eigen::Ref<const Points3>& points, Eigen::VectorXd& potential,
                                       Points3& acceleration, Eigen::VectorXd* laplacian) const {
  const Eigen::Index n = points.rows();
  potential.resize(n);
  acceleration.resize(n, 3);
  if (laplacian) laplacian->resize(n);
  const double gr = G_ * density_;
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, n, 16), [&](const tbb::blocked_range<Eigen::Index>& range) {
    if (chosen_kernel() == Kernel::avx512) {  // the arrays read once per range (same values as one by one)
      const auto count = static_cast<std::size_t>(range.size());
      std::vector<double> x(3 * count);
      for (std::size_t q = 0; q < count; ++q) {
        for (int c = 0; c < 3; ++c) x[3 * q + static_cast<std::size_t>(c)] = points(range.begin() + static_cast<Eigen::Index>(q), c);
      }
      std::vector<detail::KernelSums> sums(count);
      detail::kernel_avx512_many(*kernel_, x.data(), count, false, sums.data());
      for (std::size_t q = 0; q < count; ++q) {
        const GravitySample f = field_from_sums(sums[q], gr, false);
        const Eigen::Index i = range.begin() + static_cast<Eigen::Index>(q);
        potential(i) = f.potential;
        acceleration.row(i) = f.acceleration.transpose();
        if (laplacian) (*laplacian)(i) = f.laplacian;
      }
      return;
    }
    for (Eigen::Index i = range.begin(); i < range.end(); ++i) {
      double u = 0.0, omega = 0.0;
      Eigen::Vector3d g;
      accumulate<false>(points.row(i).transpose(), u, g, nullptr, &omega);
      potential(i) = u;
      acceleration.row(i) = g.transpose();
      if (laplacian) (*laplacian)(i) = -G_ * density_ * omega;
    }
  });
}

}  // namespace hopnav::dynamics
