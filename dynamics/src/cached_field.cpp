#include "hopnav/dynamics/cached_field.hpp"

#include <Eigen/QR>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <optional>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include "hopnav/core/error.hpp"
#include "hopnav/core/random.hpp"
#include "hopnav/raycast/scene.hpp"
#include "exterior_expansion.hpp"
#include "polynomial.hpp"

namespace hopnav::dynamics {

namespace {

constexpr std::int32_t kInside = std::numeric_limits<std::int32_t>::min();
constexpr std::int32_t kOutside = std::numeric_limits<std::int32_t>::min() + 1;
constexpr int kNodeStride = 8;  // U, gx, gy, gz, Txy, Txz, Tyz, inside flag

std::int32_t hermite_code(std::int64_t index) { return static_cast<std::int32_t>(-1 - 2 * index); }
std::int32_t fit_code(std::int64_t index) { return static_cast<std::int32_t>(-2 - 2 * index); }
bool is_leaf(std::int32_t code) { return code < 0 && code != kInside && code != kOutside; }
bool is_fit(std::int32_t code) { return ((-1 - code) & 1) != 0; }
std::int32_t leaf_index(std::int32_t code) { return (-1 - code) >> 1; }

/// Cubic Hermite basis on [0, 1] for an interval of length `size`: value weights of the two end
/// values (h00, h01) and of the two end derivatives (h10, h11, already multiplied by size), and
/// their derivatives with respect to the physical coordinate.
struct Hermite1D {
  double v[2], d[2], dv[2], dd[2];
  Hermite1D(double t, double size) {
    const double t2 = t * t, t3 = t2 * t;
    v[0] = 2 * t3 - 3 * t2 + 1;
    v[1] = -2 * t3 + 3 * t2;
    d[0] = (t3 - 2 * t2 + t) * size;
    d[1] = (t3 - t2) * size;
    dv[0] = (6 * t2 - 6 * t) / size;
    dv[1] = (-6 * t2 + 6 * t) / size;
    dd[0] = 3 * t2 - 4 * t + 1;
    dd[1] = 3 * t2 - 2 * t;
  }
};

std::uint64_t node_key(std::int64_t i, std::int64_t j, std::int64_t k) {
  return (static_cast<std::uint64_t>(i) << 42) | (static_cast<std::uint64_t>(j) << 21) | static_cast<std::uint64_t>(k);
}

struct PendingLeaf {
  std::int64_t i, j, k;  // finest-lattice origin
  int level;             // 0 = root
  bool fit;
};

struct RootTree {
  std::vector<std::int32_t> entries;  // local tree: internal = local child index, leaf = local leaf index coded
  std::vector<PendingLeaf> leaves;
  std::int32_t root_entry = kOutside;
  std::int64_t inside = 0;
};

}  // namespace

/// The construction of a cached field in named steps (CachedField's constructor runs them in
/// order). Each step reads what the earlier ones left in the builder and in the field.
struct CachedField::Builder {
  Builder(CachedField& field, const PolyhedralGravity& exact_model, const CachedFieldOptions& build_options, const mesh::TriMesh& surface)
      : cf(field), exact(exact_model), options(build_options), body(surface) {}

  CachedField& cf;  // the field being built
  const PolyhedralGravity& exact;
  const CachedFieldOptions& options;
  const mesh::TriMesh& body;  // the contact surface (exact's own mesh without one)
  bool separate = false;      // the gravity mesh is not the contact surface
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now(), fit_start;
  // The layout.
  double altitude = 0.0, surface_cell = 0.0, reach = 0.0, outer = 0.0, near_cap = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  int hermite_depth = 0, L = 0;
  // The contact surface's scene (the caller's, or one built here) and the gravity mesh's, when separate.
  std::optional<raycast::Scene> own_scene;
  const raycast::Scene* contact = nullptr;
  std::optional<raycast::Scene> gravity_scene;
  // The octree's leaves: Hermite cells and fit roots, and where each fit root's entry lives.
  std::vector<PendingLeaf> hermite, fit_roots;
  std::vector<std::size_t> fit_slot;  // tree_ index or root index
  std::vector<bool> fit_slot_is_root;
  // The lattice nodes, sorted.
  std::vector<std::uint64_t> keys;

  static double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  }

  void corner_keys(const PendingLeaf& leaf, std::uint64_t* out) const {
    const std::int64_t step = std::int64_t{1} << (L - leaf.level);
    for (int c = 0; c < 8; ++c) out[c] = node_key(leaf.i + (c & 1) * step, leaf.j + ((c >> 1) & 1) * step, leaf.k + ((c >> 2) & 1) * step);
  }

  [[nodiscard]] std::int32_t node_of(std::uint64_t key) const {
    return static_cast<std::int32_t>(std::lower_bound(keys.begin(), keys.end(), key) - keys.begin());
  }

  /// 0. Sizes from the body and the options (checked), the root grid and lattice, the scenes.
  void layout(const raycast::Scene* surface_scene) {
    // The flight region, inside tests and fit samples follow the contact surface; the values come
    // from `exact`, whose own (gravity) mesh may be a simplified copy of it.
    cf.digest_ = mesh::mesh_digest(exact.mesh());
    const std::string surface_digest = &body == &exact.mesh() ? cf.digest_ : mesh::mesh_digest(body);
    separate = surface_digest != cf.digest_;
    const double r_eq = std::cbrt(3.0 * exact.volume() / (4.0 * std::numbers::pi));
    altitude = options.altitude_m >= 0.0 ? options.altitude_m : r_eq;
    surface_cell = options.surface_cell_m > 0.0 ? options.surface_cell_m : r_eq / 40.0;
    com = exact.centroid();
    reach = (body.vertices.rowwise() - com.transpose()).rowwise().norm().maxCoeff();
    outer = options.outer_radius_m >= 0.0 ? options.outer_radius_m : 4.0 * reach;
    if (!(options.far_ratio > 0.0)) throw InputError("cached field", "far ratio must be positive");
    near_cap = options.max_cell_m > 0.0 ? options.max_cell_m : r_eq / 10.0;
    // The largest cell sits at the outer edge of the tables.
    const double max_cell = std::max({surface_cell, near_cap, options.far_ratio * std::max(outer, reach + altitude)});
    if (!(options.grading > 0.0)) throw InputError("cached field", "grading must be positive");
    if (options.fit_degree < 2 || options.fit_degree > 8) throw InputError("cached field", "fit degree must be in 2..8");
    if (options.fit_levels < 0 || options.fit_levels > 4) throw InputError("cached field", "fit levels must be in 0..4");
    if (options.fit_samples < 8) throw InputError("cached field", "at least 8 fit samples are needed");
    if (options.far_degree < 0 || options.far_degree > 11 || !(options.far_radius_ratio >= 1.5)) {
      throw InputError("cached field", "far degree must be in 0..11 and far radius ratio at least 1.5");
    }
    // Hermite cells span levels 0 (root, max_cell) .. hermite_depth (surface_cell); fitted cells may
    // split fit_levels more times; the lattice step is the smallest fitted cell.
    hermite_depth = std::max(0, static_cast<int>(std::lround(std::log2(max_cell / surface_cell))));
    cf.depth_ = hermite_depth + options.fit_levels;
    if (cf.depth_ > 16) throw InputError("cached field", "outer_radius_m / surface_cell_m is too large");
    cf.cell_ = surface_cell / static_cast<double>(1 << options.fit_levels);
    cf.root_ = surface_cell * static_cast<double>(1 << hermite_depth);
    cf.stats_.surface_cell_m = surface_cell;
    cf.stats_.altitude_m = altitude;
    cf.stats_.outer_radius_m = outer;
    cf.stats_.kernel = PolyhedralGravity::kernel_name();
    if (separate) cf.surface_digest_ = surface_digest;

    const mesh::Box3 box = mesh::bounding_box(body.vertices);
    const Eigen::Vector3d lo_corner = box.min.cwiseMin(com - Eigen::Vector3d::Constant(outer));
    const Eigen::Vector3d hi_corner = box.max.cwiseMax(com + Eigen::Vector3d::Constant(outer));
    cf.origin_ = lo_corner - Eigen::Vector3d::Constant(altitude + cf.root_);
    const Eigen::Vector3d span = (hi_corner - lo_corner) + Eigen::Vector3d::Constant(2.0 * (altitude + cf.root_));
    for (int a = 0; a < 3; ++a) cf.dims_[static_cast<std::size_t>(a)] = static_cast<std::int32_t>(std::ceil(span(a) / cf.root_));
    const std::int64_t lattice_max = static_cast<std::int64_t>(std::max({cf.dims_[0], cf.dims_[1], cf.dims_[2]})) << cf.depth_;
    if (lattice_max >= (std::int64_t{1} << 21)) throw InputError("cached field", "too many cells: raise surface_cell_m");
    L = cf.depth_;

    if (surface_scene && mesh::mesh_digest(surface_scene->mesh()) != surface_digest) throw Error("CachedField: the scene is not of the surface");
    contact = surface_scene ? surface_scene : &own_scene.emplace(body);
    if (separate) gravity_scene.emplace(exact.mesh());  // the gravity mesh's faces, for the fitted cells
  }

  /// 1. The Hermite octree, root by root (in parallel; joined in root order, so deterministic).
  ///    Cells the surface may cross stop at the surface-cell level as "fit roots".
  void build_octree() {
    const raycast::Scene& scene = *contact;
    const std::int64_t root_count = static_cast<std::int64_t>(cf.dims_[0]) * cf.dims_[1] * cf.dims_[2];
    std::vector<RootTree> trees(static_cast<std::size_t>(root_count));
    tbb::parallel_for(std::int64_t{0}, root_count, [&](std::int64_t r) {
      RootTree& t = trees[static_cast<std::size_t>(r)];
      const std::int64_t ri = r % cf.dims_[0], rj = (r / cf.dims_[0]) % cf.dims_[1], rk = r / (static_cast<std::int64_t>(cf.dims_[0]) * cf.dims_[1]);
      auto visit = [&](auto&& self, std::int64_t i, std::int64_t j, std::int64_t k, int level) -> std::int32_t {
        const double size = cf.root_ / static_cast<double>(1 << level);
        const Eigen::Vector3d lo = cf.origin_ + cf.cell_ * Eigen::Vector3d(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        const Eigen::Vector3d centre = lo + Eigen::Vector3d::Constant(0.5 * size);
        const double half_diagonal = 0.5 * std::sqrt(3.0) * size;
        const double sd = scene.closest_point(centre)->signed_distance;
        if (sd < -half_diagonal) {
          ++t.inside;
          return kInside;
        }
        const double lower = std::abs(sd) - half_diagonal;
        const double from_centre = std::max((com - centre).norm() - half_diagonal, 0.0);
        if (sd > 0.0 && lower > altitude && from_centre > outer) return kOutside;
        // Inside the flight region cells stay within max_cell; beyond it they grow with distance.
        const double cap = lower > altitude ? std::max(near_cap, options.far_ratio * from_centre) : near_cap;
        const double target = std::max(surface_cell, std::min(options.grading * std::max(lower, 0.0), cap));
        if (size > target * (1.0 + 1e-9) && level < hermite_depth) {
          const auto first = static_cast<std::int32_t>(t.entries.size());
          t.entries.resize(t.entries.size() + 8);
          const std::int64_t step = std::int64_t{1} << (L - level - 1);
          for (int c = 0; c < 8; ++c) {
            const std::int32_t e = self(self, i + (c & 1) * step, j + ((c >> 1) & 1) * step, k + ((c >> 2) & 1) * step, level + 1);
            t.entries[static_cast<std::size_t>(first + c)] = e;
          }
          return first;
        }
        const auto local = static_cast<std::int64_t>(t.leaves.size());
        // A cell either surface crosses is fitted (the exact field is not smooth across the gravity mesh).
        const bool crossed = std::abs(sd) <= half_diagonal ||
                             (gravity_scene && std::abs(gravity_scene->closest_point(centre)->signed_distance) <= half_diagonal);
        t.leaves.push_back({i, j, k, level, crossed});
        return -1 - static_cast<std::int32_t>(local);  // re-coded when joined
      };
      t.root_entry = visit(visit, ri << L, rj << L, rk << L, 0);
    });

    // Join: global numbering of Hermite cells; fit roots get placeholder codes patched in step 4.
    cf.roots_.resize(static_cast<std::size_t>(root_count));
    for (std::int64_t r = 0; r < root_count; ++r) {
      RootTree& t = trees[static_cast<std::size_t>(r)];
      std::vector<std::int32_t> code(t.leaves.size());
      std::vector<std::int64_t> fit_id(t.leaves.size(), -1);
      for (std::size_t q = 0; q < t.leaves.size(); ++q) {
        if (t.leaves[q].fit) {
          fit_id[q] = static_cast<std::int64_t>(fit_roots.size());
          code[q] = kOutside;  // placeholder
          fit_roots.push_back(t.leaves[q]);
        } else {
          code[q] = hermite_code(static_cast<std::int64_t>(hermite.size()));
          hermite.push_back(t.leaves[q]);
        }
      }
      fit_slot.resize(fit_roots.size());
      fit_slot_is_root.resize(fit_roots.size());
      const auto offset = static_cast<std::int32_t>(cf.tree_.size());
      auto translate = [&](std::int32_t e, std::size_t where, bool is_root) {
        if (e == kInside || e == kOutside) return e;
        if (e >= 0) return e + offset;
        const auto q = static_cast<std::size_t>(-1 - e);
        if (fit_id[q] >= 0) {
          fit_slot[static_cast<std::size_t>(fit_id[q])] = where;
          fit_slot_is_root[static_cast<std::size_t>(fit_id[q])] = is_root;
        }
        return code[q];
      };
      for (std::size_t q = 0; q < t.entries.size(); ++q) cf.tree_.push_back(translate(t.entries[q], cf.tree_.size(), false));
      cf.roots_[static_cast<std::size_t>(r)] = translate(t.root_entry, static_cast<std::size_t>(r), true);
      cf.stats_.inside_cells += t.inside;
      t = RootTree{};
    }
    cf.stats_.hermite_cells = static_cast<std::int64_t>(hermite.size());
    cf.stats_.tree_seconds = seconds_since(start);
  }

  /// 2. Lattice nodes of every Hermite cell and fit root, evaluated exactly (the dominant cost).
  void evaluate_nodes() {
    const raycast::Scene& scene = *contact;
    const auto node_start = std::chrono::steady_clock::now();
    keys.reserve(8 * (hermite.size() + fit_roots.size()));
    for (const auto* list : {&hermite, &fit_roots}) {
      for (const PendingLeaf& leaf : *list) {
        std::uint64_t k[8];
        corner_keys(leaf, k);
        keys.insert(keys.end(), k, k + 8);
      }
    }
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    cf.stats_.nodes = static_cast<std::int64_t>(keys.size());
    cf.nodes_.assign(keys.size() * kNodeStride, 0.0);
    const double four_pi_g_rho = 4.0 * std::numbers::pi * exact.gravitational_constant() * exact.density();
    // Nodes in batches of 32: evaluate_many reads the face arrays once per batch (same values).
    constexpr std::size_t kBatch = 32;
    tbb::parallel_for(std::size_t{0}, (keys.size() + kBatch - 1) / kBatch, [&](std::size_t batch) {
      const std::size_t first = batch * kBatch, count = std::min(kBatch, keys.size() - first);
      std::vector<Eigen::Vector3d> xs(count);
      std::vector<GravitySample> samples(count);
      for (std::size_t q = 0; q < count; ++q) {
        const std::uint64_t key = keys[first + q];
        xs[q] = cf.origin_ + cf.cell_ * Eigen::Vector3d(static_cast<double>(key >> 42), static_cast<double>((key >> 21) & 0x1fffff),
                                                  static_cast<double>(key & 0x1fffff));
      }
      exact.evaluate_many(xs.data(), count, samples.data());
      for (std::size_t q = 0; q < count; ++q) {
        const std::size_t n = first + q;
        const Eigen::Vector3d& x = xs[q];
        const GravitySample& s = samples[q];
        double* out = &cf.nodes_[n * kNodeStride];
        out[0] = s.potential;
        out[1] = s.acceleration(0);
        out[2] = s.acceleration(1);
        out[3] = s.acceleration(2);
        out[4] = s.gradient(0, 1);
        out[5] = s.gradient(0, 2);
        out[6] = s.gradient(1, 2);
        // Inside the gravity body (or the contact body, when they differ): not a fit anchor.
        const bool inside = s.laplacian < -0.75 * four_pi_g_rho || (separate && scene.closest_point(x)->signed_distance <= 0.0);
        out[7] = inside ? 1.0 : 0.0;
      }
    });
    cf.stats_.node_seconds = seconds_since(node_start);
  }

  /// 3. Hermite cells: node ids, hanging-node constraints, and the third mixed derivative.
  void finish_hermite_cells() {
    fit_start = std::chrono::steady_clock::now();
    cf.hermite_nodes_.resize(8 * hermite.size());
    cf.hermite_uxyz_.resize(8 * hermite.size());
    tbb::parallel_for(std::size_t{0}, hermite.size(), [&](std::size_t h) {
      std::uint64_t k[8];
      corner_keys(hermite[h], k);
      for (int c = 0; c < 8; ++c) cf.hermite_nodes_[8 * h + static_cast<std::size_t>(c)] = node_of(k[c]);
    });
    // Corner third derivatives from finite differences of the cell's own second derivatives,
    // averaged over the three ways of taking them.
    auto third_derivatives = [&](std::size_t h) {
      const std::int32_t* id = &cf.hermite_nodes_[8 * h];
      const double size = cf.root_ / static_cast<double>(1 << hermite[h].level);
      auto value = [&](int c, int slot) { return cf.nodes_[static_cast<std::size_t>(id[c]) * kNodeStride + static_cast<std::size_t>(slot)]; };
      for (int c = 0; c < 8; ++c) {
        const int x0 = c & ~1, y0 = c & ~2, z0 = c & ~4;
        const double dz_txy = (value(z0 | 4, 4) - value(z0, 4)) / size;
        const double dy_txz = (value(y0 | 2, 5) - value(y0, 5)) / size;
        const double dx_tyz = (value(x0 | 1, 6) - value(x0, 6)) / size;
        cf.hermite_uxyz_[8 * h + static_cast<std::size_t>(c)] = (dz_txy + dy_txz + dx_tyz) / 3.0;
      }
    };
    // A node of a small cell that lies on the face of a larger neighbour (a hanging node) takes its
    // data from the larger cell's interpolant, so that U is continuous across every face: then
    // g = ∇U of one continuous potential and free flight conserves energy.
    struct Hanging {
      std::int32_t node;
      std::int32_t coarse;
      int level;
    };
    std::vector<std::vector<Hanging>> found(hermite.size());
    tbb::parallel_for(std::size_t{0}, hermite.size(), [&](std::size_t h) {
      const PendingLeaf& leaf = hermite[h];
      const double size = cf.root_ / static_cast<double>(1 << leaf.level);
      const Eigen::Vector3d lo = cf.origin_ + cf.cell_ * Eigen::Vector3d(static_cast<double>(leaf.i), static_cast<double>(leaf.j), static_cast<double>(leaf.k));
      for (int axis = 0; axis < 3; ++axis) {
        for (int side = 0; side < 2; ++side) {
          Eigen::Vector3d p = lo + Eigen::Vector3d::Constant(0.5 * size);
          p(axis) = lo(axis) + (side ? size + 0.25 * cf.cell_ : -0.25 * cf.cell_);
          std::int32_t code = 0;
          Eigen::Vector3d other_lo;
          double other = 0.0;
          if (!cf.locate(p, code, other_lo, other) || is_fit(code) || other <= size * (1.0 + 1e-9)) continue;
          const std::int32_t coarse = leaf_index(code);
          const int coarse_level = hermite[static_cast<std::size_t>(coarse)].level;
          const std::int64_t coarse_step = std::int64_t{1} << (L - coarse_level);
          for (int c = 0; c < 8; ++c) {
            if (((c >> axis) & 1) != side) continue;  // corners on this face
            const std::int64_t ci = leaf.i + (c & 1) * (std::int64_t{1} << (L - leaf.level));
            const std::int64_t cj = leaf.j + ((c >> 1) & 1) * (std::int64_t{1} << (L - leaf.level));
            const std::int64_t ck = leaf.k + ((c >> 2) & 1) * (std::int64_t{1} << (L - leaf.level));
            const PendingLeaf& big = hermite[static_cast<std::size_t>(coarse)];
            if ((ci - big.i) % coarse_step == 0 && (cj - big.j) % coarse_step == 0 && (ck - big.k) % coarse_step == 0) continue;
            found[h].push_back({cf.hermite_nodes_[8 * h + static_cast<std::size_t>(c)], coarse, coarse_level});
          }
        }
      }
    });
    std::vector<Hanging> hanging;
    for (auto& f : found) hanging.insert(hanging.end(), f.begin(), f.end());
    found.clear();
    // One constraint per node: the largest neighbour (lowest level) wins, ties by cell index.
    std::sort(hanging.begin(), hanging.end(), [](const Hanging& a, const Hanging& b) {
      return a.node != b.node ? a.node < b.node : a.level != b.level ? a.level < b.level : a.coarse < b.coarse;
    });
    hanging.erase(std::unique(hanging.begin(), hanging.end(), [](const Hanging& a, const Hanging& b) { return a.node == b.node; }),
                  hanging.end());
    std::stable_sort(hanging.begin(), hanging.end(), [](const Hanging& a, const Hanging& b) { return a.level < b.level; });
    cf.stats_.hanging_nodes = static_cast<std::int64_t>(hanging.size());
    tbb::parallel_for(std::size_t{0}, hermite.size(), third_derivatives);
    // Coarse levels first: a constrained node's source cell is itself final by then.
    for (std::size_t begin = 0; begin < hanging.size();) {
      std::size_t end = begin;
      while (end < hanging.size() && hanging[end].level == hanging[begin].level) ++end;
      tbb::parallel_for(begin, end, [&](std::size_t q) {
        const Hanging& c = hanging[q];
        const std::uint64_t key = keys[static_cast<std::size_t>(c.node)];
        const Eigen::Vector3d x = cf.origin_ + cf.cell_ * Eigen::Vector3d(static_cast<double>(key >> 42), static_cast<double>((key >> 21) & 0x1fffff),
                                                                   static_cast<double>(key & 0x1fffff));
        const PendingLeaf& big = hermite[static_cast<std::size_t>(c.coarse)];
        const double size = cf.root_ / static_cast<double>(1 << big.level);
        const Eigen::Vector3d lo = cf.origin_ + cf.cell_ * Eigen::Vector3d(static_cast<double>(big.i), static_cast<double>(big.j), static_cast<double>(big.k));
        double d[7];
        cf.hermite_derivatives(c.coarse, (x - lo) / size, size, d);
        double* node = &cf.nodes_[static_cast<std::size_t>(c.node) * kNodeStride];
        for (int slot = 0; slot < 7; ++slot) node[slot] = d[slot];
      });
      // Cells touching the constrained nodes need their third derivatives again.
      tbb::parallel_for(std::size_t{0}, hermite.size(), [&](std::size_t h) {
        if (hermite[h].level > hanging[begin].level) third_derivatives(h);
      });
      begin = end;
    }
  }

  /// 4. Cells the surface crosses: harmonic polynomials fitted to the field outside the body, split
  ///    where one polynomial cannot follow it. Each fit root is processed on its own (in parallel)
  ///    into a small subtree, then spliced in, in fit-root order.
  void fit_surface_cells() {
    const raycast::Scene& scene = *contact;
    const auto exponents = detail::monomial_exponents(options.fit_degree);
    const Eigen::MatrixXd basis = detail::harmonic_basis(options.fit_degree);
    const auto far_exponents = detail::monomial_exponents(3);
    cf.fit_terms_ = static_cast<int>(exponents.size());
    struct FitTree {
      std::vector<std::int32_t> entries;  // local: ≥0 local child block, fit leaves coded locally
      std::vector<double> coeffs;
      std::int32_t top = kInside;
      std::int64_t leaves = 0, splits = 0;
      double worst = 0.0;
    };
    std::vector<FitTree> fit_trees(fit_roots.size());
    tbb::parallel_for(std::size_t{0}, fit_roots.size(), [&](std::size_t f) {
      const PendingLeaf& leaf = fit_roots[f];
      FitTree& out = fit_trees[f];
      const double size = cf.root_ / static_cast<double>(1 << leaf.level);
      const Eigen::Vector3d lo = cf.origin_ + cf.cell_ * Eigen::Vector3d(static_cast<double>(leaf.i), static_cast<double>(leaf.j), static_cast<double>(leaf.k));
      const Eigen::Vector3d centre = lo + Eigen::Vector3d::Constant(0.5 * size);
      std::vector<std::int32_t> near;
      (gravity_scene ? *gravity_scene : scene).faces_within(centre, (options.near_radius_cells + 0.5 * std::sqrt(3.0)) * size, near);
      std::sort(near.begin(), near.end());
      const PolyhedralGravity::FacePatch patch = exact.face_patch(near.data(), near.size());
      // The far part (all but the near faces) is smooth here: a cubic through the corner values
      // and gradients (consistent per-face potentials, so gradient = ∇ value).
      std::uint64_t k[8];
      corner_keys(leaf, k);
      Eigen::MatrixXd a_far(32, static_cast<Eigen::Index>(far_exponents.size()));
      Eigen::VectorXd b_far(32);
      Eigen::VectorXd mono;
      Eigen::MatrixX3d mono_grad;
      std::vector<std::pair<Eigen::Vector3d, const double*>> outside_corners;
      for (int c = 0; c < 8; ++c) {
        const double* node = &cf.nodes_[static_cast<std::size_t>(node_of(k[c])) * kNodeStride];
        const Eigen::Vector3d corner = lo + size * Eigen::Vector3d(c & 1, (c >> 1) & 1, (c >> 2) & 1);
        if (node[7] == 0.0) outside_corners.emplace_back(corner, node);
        double un = 0.0;
        Eigen::Vector3d gn;
        exact.face_potentials(corner, patch, un, gn);
        detail::monomials(far_exponents, (corner - centre) / size, mono, mono_grad);
        a_far.row(4 * c) = mono.transpose();
        b_far(4 * c) = node[0] - un;
        for (int d = 0; d < 3; ++d) {
          a_far.row(4 * c + 1 + d) = mono_grad.col(d).transpose();
          b_far(4 * c + 1 + d) = (node[1 + d] - gn(d)) * size;
        }
      }
      const Eigen::VectorXd far = a_far.colPivHouseholderQr().solve(b_far);
      auto field_at = [&](const Eigen::Vector3d& p, double& u, Eigen::Vector3d& g) {
        exact.face_potentials(p, patch, u, g);
        detail::monomials(far_exponents, (p - centre) / size, mono, mono_grad);
        u += mono.dot(far);
        g += mono_grad.transpose() * far / size;
      };

      // Fits the cell (cell_lo, edge) and returns its local entry; splits it when the fit is poor.
      auto fit_cell = [&](auto&& self, const Eigen::Vector3d& cell_lo, double edge, int depth, std::uint64_t path) -> std::int32_t {
        const Eigen::Vector3d c0 = cell_lo + Eigen::Vector3d::Constant(0.5 * edge);
        if (scene.closest_point(c0)->signed_distance < -0.5 * std::sqrt(3.0) * edge) return kInside;
        core::Rng rng(options.seed, (static_cast<std::uint64_t>(f) << 24) ^ path);
        std::vector<std::pair<Eigen::Vector3d, std::pair<double, Eigen::Vector3d>>> data;
        const auto wanted = static_cast<std::size_t>(options.fit_samples);
        // With a separate gravity mesh the samples are taken outside both bodies, so that the fit is
        // harmonic and continues the gravity mesh's exterior field into the thin gaps where that mesh
        // bulges out of the contact surface (no mass is there); only a cell with no such sample
        // falls back to the gravity mesh's interior field.
        for (int pass = 0; pass < (gravity_scene ? 2 : 1) && data.empty(); ++pass) {
          const bool outside_gravity = gravity_scene && pass == 0;
          for (int attempt = 0; attempt < 40 * options.fit_samples && data.size() < wanted; ++attempt) {
            // Samples outside the body in the cell (inflated by 10%), some pushed just off the surface.
            Eigen::Vector3d p = c0 + 0.55 * edge * Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
            const auto sp = scene.closest_point(p);
            if (sp->signed_distance <= 0.0) {
              if (sp->distance <= 0.0) continue;
              p = sp->point + (sp->point - p).normalized() * edge * rng.uniform(0.005, 0.3);
              if (((p - c0).array().abs() > 0.55 * edge).any()) continue;
              if (scene.closest_point(p)->signed_distance <= 0.0) continue;
            }
            if (outside_gravity && gravity_scene->closest_point(p)->signed_distance <= 0.0) continue;
            double u = 0.0;
            Eigen::Vector3d g;
            field_at(p, u, g);
            data.push_back({p, {u, g}});
          }
        }
        for (const auto& [corner, node] : outside_corners) {  // exact corners anchor the fit
          if (((corner - c0).array().abs() <= 0.5 * edge * (1.0 + 1e-9)).all()) {
            data.push_back({corner, {node[0], Eigen::Vector3d(node[1], node[2], node[3])}});
          }
        }
        if (data.empty()) return kInside;  // no outside point found: the cell is (numerically) inside
        const auto rows = static_cast<Eigen::Index>(4 * data.size());
        Eigen::MatrixXd a(rows, basis.cols());
        Eigen::VectorXd b(rows);
        for (std::size_t q = 0; q < data.size(); ++q) {
          detail::monomials(exponents, (data[q].first - c0) / edge, mono, mono_grad);
          const auto r = static_cast<Eigen::Index>(4 * q);
          a.row(r) = mono.transpose() * basis;
          b(r) = data[q].second.first;
          for (int d = 0; d < 3; ++d) {
            a.row(r + 1 + d) = mono_grad.col(d).transpose() * basis;
            b(r + 1 + d) = data[q].second.second(d) * edge;
          }
        }
        const Eigen::VectorXd coeffs = basis * a.householderQr().solve(b);
        double misfit = 0.0;
        for (std::size_t q = 0; q < data.size(); ++q) {
          detail::monomials(exponents, (data[q].first - c0) / edge, mono, mono_grad);
          const Eigen::Vector3d g = mono_grad.transpose() * coeffs / edge;
          misfit = std::max(misfit, (g - data[q].second.second).norm() / data[q].second.second.norm());
        }
        if (misfit > options.fit_tolerance && depth < options.fit_levels) {
          ++out.splits;
          const auto first = static_cast<std::int32_t>(out.entries.size());
          out.entries.resize(out.entries.size() + 8);
          for (int c = 0; c < 8; ++c) {
            const Eigen::Vector3d child_lo = cell_lo + 0.5 * edge * Eigen::Vector3d(c & 1, (c >> 1) & 1, (c >> 2) & 1);
            const std::int32_t e = self(self, child_lo, 0.5 * edge, depth + 1, path * 8 + static_cast<std::uint64_t>(c) + 1);
            out.entries[static_cast<std::size_t>(first + c)] = e;
          }
          return first;
        }
        out.worst = std::max(out.worst, misfit);
        const auto index = out.leaves++;
        out.coeffs.insert(out.coeffs.end(), coeffs.data(), coeffs.data() + cf.fit_terms_);
        return fit_code(index);  // local numbering; offset when spliced
      };
      out.top = fit_cell(fit_cell, lo, size, 0, 0);
    });

    // Splice the fitted subtrees into the tree, in fit-root order.
    std::int64_t fit_base = 0;
    for (std::size_t f = 0; f < fit_trees.size(); ++f) {
      FitTree& t = fit_trees[f];
      const auto offset = static_cast<std::int32_t>(cf.tree_.size());
      auto translate = [&](std::int32_t e) {
        if (e == kInside || e == kOutside) return e;
        if (e >= 0) return e + offset;
        return fit_code(leaf_index(e) + fit_base);
      };
      for (std::int32_t e : t.entries) cf.tree_.push_back(translate(e));
      const std::int32_t top = translate(t.top);
      if (fit_slot_is_root[f]) {
        cf.roots_[fit_slot[f]] = top;
      } else {
        cf.tree_[fit_slot[f]] = top;
      }
      cf.fits_.insert(cf.fits_.end(), t.coeffs.begin(), t.coeffs.end());
      fit_base += t.leaves;
      cf.stats_.split_fits += t.splits;
      cf.stats_.worst_fit_residual = std::max(cf.stats_.worst_fit_residual, t.worst);
      t = FitTree{};
    }
    cf.stats_.fitted_cells = fit_base;
    cf.stats_.fit_seconds = seconds_since(fit_start);
  }

  /// 5. The multipole series beyond the tables; the table sizes and the build time.
  void fit_far_series() {
    if (options.far_degree > 0) {
      const detail::ExteriorExpansion far = detail::fit_exterior_expansion(exact, options.far_radius_ratio * reach, options.far_degree,
                                                                           std::max(400, 12 * (options.far_degree + 1) * (options.far_degree + 1)));
      cf.far_centre_ = far.centre;
      cf.far_radius_ = far.radius_m;
      cf.far_coefficients_ = far.coefficients;
    }
    cf.stats_.bytes = static_cast<std::int64_t>(sizeof(std::int32_t) * (cf.roots_.size() + cf.tree_.size() + cf.hermite_nodes_.size()) +
                                             sizeof(double) * (cf.hermite_uxyz_.size() + cf.nodes_.size() + cf.fits_.size()));
    cf.stats_.build_seconds = seconds_since(start);
  }
};

CachedField::CachedField(const PolyhedralGravity& exact, const CachedFieldOptions& options, const mesh::TriMesh* surface,
                         const raycast::Scene* surface_scene)
    : exact_(&exact), options_(options) {
  Builder b(*this, exact, options, surface ? *surface : exact.mesh());
  b.layout(surface_scene);
  b.build_octree();
  b.evaluate_nodes();
  b.finish_hermite_cells();
  b.fit_surface_cells();
  b.fit_far_series();
}

bool CachedField::locate(const Eigen::Vector3d& x, std::int32_t& code, Eigen::Vector3d& t, double& size) const {
  const int L = depth_;
  const double inv_cell = 1.0 / cell_;
  const double qx = (x(0) - origin_(0)) * inv_cell, qy = (x(1) - origin_(1)) * inv_cell, qz = (x(2) - origin_(2)) * inv_cell;
  const double fi = std::floor(qx), fj = std::floor(qy), fk = std::floor(qz);
  const double span = static_cast<double>(std::int64_t{1} << L);
  if (!(fi >= 0.0 && fj >= 0.0 && fk >= 0.0 && fi < dims_[0] * span && fj < dims_[1] * span && fk < dims_[2] * span)) return false;
  const auto i = static_cast<std::int64_t>(fi), j = static_cast<std::int64_t>(fj), k = static_cast<std::int64_t>(fk);
  std::int32_t e = roots_[static_cast<std::size_t>((i >> L) + dims_[0] * ((j >> L) + static_cast<std::int64_t>(dims_[1]) * (k >> L)))];
  int level = 0;
  while (e >= 0) {
    ++level;
    const int bit = L - level;
    const int child = static_cast<int>(((i >> bit) & 1) | (((j >> bit) & 1) << 1) | (((k >> bit) & 1) << 2));
    e = tree_[static_cast<std::size_t>(e + child)];
  }
  code = e;
  if (!is_leaf(e)) return false;
  // Local coordinates in the leaf, in lattice units (exact powers of two, so no division).
  const int shift = L - level;
  const double scale = std::ldexp(1.0, -shift);
  t = Eigen::Vector3d((qx - static_cast<double>((i >> shift) << shift)) * scale, (qy - static_cast<double>((j >> shift) << shift)) * scale,
                      (qz - static_cast<double>((k >> shift) << shift)) * scale);
  size = cell_ * std::ldexp(1.0, shift);
  return true;
}

void CachedField::evaluate_hermite(std::int32_t cell, const Eigen::Vector3d& t, double size, double& u,
                                   Eigen::Vector3d& g) const {
  // The interpolant is a contraction of a 4×4×4 tensor W[(a,sx)][(b,sy)][(d,sz)] — corner (a,b,d),
  // with value (s = 0) or derivative (s = 1) basis along each axis — with per-axis basis vectors.
  // Contracting z, then y, then x costs about 200 multiply-adds for U and ∇U together.
  const Hermite1D hx(t(0), size), hy(t(1), size), hz(t(2), size);
  const double X[4] = {hx.v[0], hx.d[0], hx.v[1], hx.d[1]}, dX[4] = {hx.dv[0], hx.dd[0], hx.dv[1], hx.dd[1]};
  const double Y[4] = {hy.v[0], hy.d[0], hy.v[1], hy.d[1]}, dY[4] = {hy.dv[0], hy.dd[0], hy.dv[1], hy.dd[1]};
  const double Z[4] = {hz.v[0], hz.d[0], hz.v[1], hz.d[1]}, dZ[4] = {hz.dv[0], hz.dd[0], hz.dv[1], hz.dd[1]};
  const std::int32_t* id = &hermite_nodes_[8 * static_cast<std::size_t>(cell)];
  const double* uxyz = &hermite_uxyz_[8 * static_cast<std::size_t>(cell)];
  double A[4][4], Az[4][4];  // [x index][y index] after contracting z with Z and dZ
  for (int a = 0; a < 2; ++a) {
    for (int b = 0; b < 2; ++b) {
      const double* n0 = &nodes_[static_cast<std::size_t>(id[a | (b << 1)]) * kNodeStride];
      const double* n1 = &nodes_[static_cast<std::size_t>(id[a | (b << 1) | 4]) * kNodeStride];
      // Entry k = sx + 2 sy + 4 sz: U, Ux, Uy, Uxy, Uz, Uxz, Uyz, Uxyz.
      const double t0[8] = {n0[0], n0[1], n0[2], n0[4], n0[3], n0[5], n0[6], uxyz[a | (b << 1)]};
      const double t1[8] = {n1[0], n1[1], n1[2], n1[4], n1[3], n1[5], n1[6], uxyz[a | (b << 1) | 4]};
      for (int sx = 0; sx < 2; ++sx) {
        for (int sy = 0; sy < 2; ++sy) {
          const int k = sx | (sy << 1);  // z-value entry k, z-derivative entry k | 4
          const double w00 = t0[k], w01 = t0[k | 4], w10 = t1[k], w11 = t1[k | 4];
          A[2 * a + sx][2 * b + sy] = w00 * Z[0] + w01 * Z[1] + w10 * Z[2] + w11 * Z[3];
          Az[2 * a + sx][2 * b + sy] = w00 * dZ[0] + w01 * dZ[1] + w10 * dZ[2] + w11 * dZ[3];
        }
      }
    }
  }
  double B[4], By[4], Bz[4];
  for (int i = 0; i < 4; ++i) {
    B[i] = A[i][0] * Y[0] + A[i][1] * Y[1] + A[i][2] * Y[2] + A[i][3] * Y[3];
    By[i] = A[i][0] * dY[0] + A[i][1] * dY[1] + A[i][2] * dY[2] + A[i][3] * dY[3];
    Bz[i] = Az[i][0] * Y[0] + Az[i][1] * Y[1] + Az[i][2] * Y[2] + Az[i][3] * Y[3];
  }
  u = B[0] * X[0] + B[1] * X[1] + B[2] * X[2] + B[3] * X[3];
  g = Eigen::Vector3d(B[0] * dX[0] + B[1] * dX[1] + B[2] * dX[2] + B[3] * dX[3],
                      By[0] * X[0] + By[1] * X[1] + By[2] * X[2] + By[3] * X[3],
                      Bz[0] * X[0] + Bz[1] * X[1] + Bz[2] * X[2] + Bz[3] * X[3]);
}

void CachedField::hermite_derivatives(std::int32_t cell, const Eigen::Vector3d& t, double size, double out[7]) const {
  const Hermite1D hx(t(0), size), hy(t(1), size), hz(t(2), size);
  const double X[2][4] = {{hx.v[0], hx.d[0], hx.v[1], hx.d[1]}, {hx.dv[0], hx.dd[0], hx.dv[1], hx.dd[1]}};
  const double Y[2][4] = {{hy.v[0], hy.d[0], hy.v[1], hy.d[1]}, {hy.dv[0], hy.dd[0], hy.dv[1], hy.dd[1]}};
  const double Z[2][4] = {{hz.v[0], hz.d[0], hz.v[1], hz.d[1]}, {hz.dv[0], hz.dd[0], hz.dv[1], hz.dd[1]}};
  const std::int32_t* id = &hermite_nodes_[8 * static_cast<std::size_t>(cell)];
  const double* uxyz = &hermite_uxyz_[8 * static_cast<std::size_t>(cell)];
  double W[4][4][4];
  for (int c = 0; c < 8; ++c) {
    const int a = c & 1, b = (c >> 1) & 1, e = (c >> 2) & 1;
    const double* n = &nodes_[static_cast<std::size_t>(id[c]) * kNodeStride];
    const double w[8] = {n[0], n[1], n[2], n[4], n[3], n[5], n[6], uxyz[c]};  // k = sx + 2 sy + 4 sz
    for (int k = 0; k < 8; ++k) W[2 * a + (k & 1)][2 * b + ((k >> 1) & 1)][2 * e + ((k >> 2) & 1)] = w[k];
  }
  auto contract = [&](int dx, int dy, int dz) {
    double sum = 0.0;
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) {
        for (int k = 0; k < 4; ++k) sum += W[i][j][k] * X[dx][i] * Y[dy][j] * Z[dz][k];
      }
    }
    return sum;
  };
  out[0] = contract(0, 0, 0);
  out[1] = contract(1, 0, 0);
  out[2] = contract(0, 1, 0);
  out[3] = contract(0, 0, 1);
  out[4] = contract(1, 1, 0);
  out[5] = contract(1, 0, 1);
  out[6] = contract(0, 1, 1);
}

void CachedField::evaluate_fit(std::int32_t cell, const Eigen::Vector3d& t, double size, double& u,
                               Eigen::Vector3d& g) const {
  // Local coordinates in [-0.5, 0.5] about the cell centre, as in the fit. p[a] = x^a and
  // dp[a] = a x^(a-1), so each monomial term and its gradient need no branches.
  const Eigen::Vector3d p = t - Eigen::Vector3d::Constant(0.5);
  const int degree = options_.fit_degree;
  double px[10], py[10], pz[10], dpx[10], dpy[10], dpz[10];
  px[0] = py[0] = pz[0] = 1.0;
  dpx[0] = dpy[0] = dpz[0] = 0.0;
  for (int k = 1; k <= degree; ++k) {
    px[k] = px[k - 1] * p(0);
    py[k] = py[k - 1] * p(1);
    pz[k] = pz[k - 1] * p(2);
    dpx[k] = k * px[k - 1];
    dpy[k] = k * py[k - 1];
    dpz[k] = k * pz[k - 1];
  }
  const double* c = &fits_[static_cast<std::size_t>(cell) * static_cast<std::size_t>(fit_terms_)];
  double value = 0.0, gx = 0.0, gy = 0.0, gz = 0.0;
  int q = 0;
  for (int d = 0; d <= degree; ++d) {
    for (int a = d; a >= 0; --a) {
      for (int b = d - a; b >= 0; --b, ++q) {
        const int e = d - a - b;
        const double cq = c[q], yz = py[b] * pz[e];
        value += cq * px[a] * yz;
        gx += cq * dpx[a] * yz;
        gy += cq * px[a] * dpy[b] * pz[e];
        gz += cq * px[a] * py[b] * dpz[e];
      }
    }
  }
  u = value;
  g = Eigen::Vector3d(gx, gy, gz) / size;
}

void CachedField::potential_acceleration(const Eigen::Vector3d& x, double& potential, Eigen::Vector3d& acceleration) const {
  std::int32_t code = 0;
  Eigen::Vector3d t;
  double size = 0.0;
  if (!locate(x, code, t, size)) {
    if (code == kInside) {
      // A trial stage inside the body (see the class comment): a point mass.
      const Eigen::Vector3d d = x - exact_->centroid();
      const double r = std::max(d.norm(), cell_);
      potential = exact_->gm() / r;
      acceleration = -(exact_->gm() / (r * r * r)) * d;
    } else if (!far_coefficients_.empty() && (x - far_centre_).norm() >= far_radius_) {
      far_field(x, potential, acceleration);
    } else {
      exact_->potential_acceleration(x, potential, acceleration);
    }
    return;
  }
  if (is_fit(code)) {
    evaluate_fit(leaf_index(code), t, size, potential, acceleration);
  } else {
    evaluate_hermite(leaf_index(code), t, size, potential, acceleration);
  }
}

void CachedField::far_field(const Eigen::Vector3d& x, double& u, Eigen::Vector3d& g) const {
  detail::evaluate_exterior(far_centre_, far_radius_, options_.far_degree, far_coefficients_.data(), x, u, g);
}

bool CachedField::covers(const Eigen::Vector3d& x) const {
  std::int32_t code = 0;
  Eigen::Vector3d origin;
  double size = 0.0;
  return locate(x, code, origin, size);
}

}  // namespace hopnav::dynamics
