// Saving and loading the cached field's tables (HDF5, through core::H5File).
#include <algorithm>
#include <cmath>
#include <limits>

#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/core/error.hpp"

namespace hopnav::dynamics {

namespace {
const core::FileFormat kFormat{"hopnav-cached-field", 2, "cached field", ""};

template <class T>
std::vector<std::uint64_t> rows_of(const std::vector<T>& v, std::size_t width) {
  return {static_cast<std::uint64_t>(v.size() / width), static_cast<std::uint64_t>(width)};
}
/// The octree must be a tree that locate() can walk: each block of 8 entries reached at most once,
/// from a root or from an earlier block (the builder appends children after their parent, so a
/// link backwards or to itself can only come from a corrupt or crafted file, and would make
/// locate() loop forever), and no block deeper than the stored depth (locate() uses one bit of the
/// lattice index per level). Throws InputError naming `file`.
void check_tree(const std::vector<std::int32_t>& roots, const std::vector<std::int32_t>& tree, int depth, const std::string& file,
                const std::string& group) {
  const std::size_t blocks = tree.size() / 8;
  std::vector<std::uint8_t> level(blocks, 0);  // 0: not reached
  for (const std::int32_t e : roots) {
    if (e < 0) continue;
    const auto b = static_cast<std::size_t>(e) / 8;
    if (level[b] != 0) throw InputError(file, group + ": octree block " + std::to_string(b) + " is the child of two roots");
    if (depth < 1) throw InputError(file, group + ": octree deeper than its stored depth " + std::to_string(depth));
    level[b] = 1;
  }
  for (std::size_t b = 0; b < blocks; ++b) {
    for (std::size_t c = 8 * b; c < 8 * b + 8; ++c) {
      const std::int32_t e = tree[c];
      if (e < 0) continue;
      const auto child = static_cast<std::size_t>(e) / 8;
      if (child <= b) throw InputError(file, group + ": octree block " + std::to_string(b) + " links back to block " + std::to_string(child) + " (a cycle)");
      if (level[b] == 0) continue;  // unreachable: never walked
      if (level[child] != 0) throw InputError(file, group + ": octree block " + std::to_string(child) + " has two parents");
      if (level[b] >= depth) throw InputError(file, group + ": octree deeper than its stored depth " + std::to_string(depth));
      level[child] = static_cast<std::uint8_t>(level[b] + 1);
    }
  }
}

}  // namespace

void CachedField::save(core::H5File& file, const std::string& group) const {
  file.create_group(group);
  core::stamp_format(file, kFormat, group);
  file.set_attribute(group, "mesh_digest", digest_);
  if (!surface_digest_.empty()) file.set_attribute(group, "surface_digest", surface_digest_);
  file.set_attribute(group, "density_kg_m3", exact_->density());
  file.set_attribute(group, "G", exact_->gravitational_constant());
  file.set_attribute(group, "origin_m", std::vector<double>{origin_(0), origin_(1), origin_(2)});
  file.set_attribute(group, "lattice_step_m", cell_);
  file.set_attribute(group, "root_cell_m", root_);
  file.set_attribute(group, "depth", static_cast<std::int64_t>(depth_));
  file.set_attribute(group, "root_dims", std::vector<double>{static_cast<double>(dims_[0]), static_cast<double>(dims_[1]), static_cast<double>(dims_[2])});
  file.set_attribute(group, "fit_degree", static_cast<std::int64_t>(options_.fit_degree));
  file.set_attribute(group, "altitude_m", stats_.altitude_m);
  file.set_attribute(group, "surface_cell_m", stats_.surface_cell_m);
  file.set_attribute(group, "far_ratio", options_.far_ratio);
  file.set_attribute(group, "max_cell_m", options_.max_cell_m);
  file.set_attribute(group, "outer_radius_m", stats_.outer_radius_m);
  file.set_attribute(group, "grading", options_.grading);
  file.set_attribute(group, "fit_samples", static_cast<std::int64_t>(options_.fit_samples));
  file.set_attribute(group, "fit_tolerance", options_.fit_tolerance);
  file.set_attribute(group, "fit_levels", static_cast<std::int64_t>(options_.fit_levels));
  file.set_attribute(group, "near_radius_cells", options_.near_radius_cells);
  file.set_attribute(group, "seed", static_cast<std::int64_t>(options_.seed));
  file.set_attribute(group, "build_seconds", stats_.build_seconds);
  file.set_attribute(group, "kernel", stats_.kernel);
  file.write(group + "/roots", roots_.data(), {roots_.size()});
  file.write(group + "/tree", tree_.data(), {tree_.size()});
  file.write(group + "/hermite_nodes", hermite_nodes_.data(), rows_of(hermite_nodes_, 8));
  file.write(group + "/hermite_uxyz", hermite_uxyz_.data(), rows_of(hermite_uxyz_, 8));
  file.write(group + "/nodes", nodes_.data(), rows_of(nodes_, 8));
  file.write(group + "/fits", fits_.data(), rows_of(fits_, static_cast<std::size_t>(std::max(fit_terms_, 1))));
  file.set_attribute(group, "far_degree", static_cast<std::int64_t>(options_.far_degree));
  file.set_attribute(group, "far_radius_m", far_radius_);
  file.set_attribute(group, "far_centre_m", std::vector<double>{far_centre_(0), far_centre_(1), far_centre_(2)});
  if (!far_coefficients_.empty()) file.write(group + "/far_coefficients", far_coefficients_.data(), {far_coefficients_.size()});
}

CachedField CachedField::load(const core::H5File& file, const PolyhedralGravity& exact, const std::string& group,
                              const mesh::TriMesh* surface) {
  const std::string name = file.path().string();
  auto fail = [&](const std::string& what) -> CachedField { throw InputError(name, what); };
  if (!file.exists(group)) fail("no cached gravity field at " + group + " (run hopnav preprocess)");
  core::check_format(file, kFormat, group);
  CachedField f;
  f.exact_ = &exact;
  f.digest_ = file.string_attribute(group, "mesh_digest").value_or("");
  if (f.digest_ != mesh::mesh_digest(exact.mesh())) {
    fail("the cached gravity field was built for another gravity mesh; rebuild it (hopnav preprocess)");
  }
  f.surface_digest_ = file.string_attribute(group, "surface_digest").value_or("");
  const std::string surface_digest = surface ? mesh::mesh_digest(*surface) : f.digest_;
  if ((f.surface_digest_.empty() ? f.digest_ : f.surface_digest_) != surface_digest) {
    fail("the cached gravity field was built for another contact surface; rebuild it (hopnav preprocess)");
  }
  const double density = file.double_attribute(group, "density_kg_m3").value_or(-1.0);
  const double G = file.double_attribute(group, "G").value_or(-1.0);
  if (density != exact.density() || G != exact.gravitational_constant()) {
    fail("the cached gravity field was built for density " + std::to_string(density) + " kg/m^3 and G " + std::to_string(G) +
         ", not " + std::to_string(exact.density()) + " and " + std::to_string(exact.gravitational_constant()) + "; rebuild it");
  }
  const auto origin = file.doubles_attribute(group, "origin_m");
  const auto dims = file.doubles_attribute(group, "root_dims");
  if (!origin || origin->size() != 3 || !dims || dims->size() != 3) fail(group + ": missing geometry attributes");
  f.origin_ = Eigen::Vector3d((*origin)[0], (*origin)[1], (*origin)[2]);
  for (const double d : *dims) {
    if (!(d >= 1.0 && d <= double{1 << 20}) || d != std::floor(d)) fail(group + ": corrupt root_dims");
  }
  if (!f.origin_.allFinite()) fail(group + ": corrupt origin_m");
  for (int a = 0; a < 3; ++a) f.dims_[static_cast<std::size_t>(a)] = static_cast<std::int32_t>((*dims)[static_cast<std::size_t>(a)]);
  f.cell_ = file.double_attribute(group, "lattice_step_m").value_or(0.0);
  f.root_ = file.double_attribute(group, "root_cell_m").value_or(0.0);
  f.depth_ = static_cast<int>(file.int_attribute(group, "depth").value_or(-1));
  f.options_.fit_degree = static_cast<int>(file.int_attribute(group, "fit_degree").value_or(-1));
  f.options_.altitude_m = file.double_attribute(group, "altitude_m").value_or(-1.0);
  f.options_.surface_cell_m = file.double_attribute(group, "surface_cell_m").value_or(-1.0);
  f.options_.far_ratio = file.double_attribute(group, "far_ratio").value_or(0.0);
  f.options_.max_cell_m = file.double_attribute(group, "max_cell_m").value_or(-1.0);
  f.options_.outer_radius_m = file.double_attribute(group, "outer_radius_m").value_or(0.0);
  f.stats_.outer_radius_m = f.options_.outer_radius_m;
  f.options_.grading = file.double_attribute(group, "grading").value_or(0.0);
  f.options_.fit_samples = static_cast<int>(file.int_attribute(group, "fit_samples").value_or(0));
  f.options_.fit_tolerance = file.double_attribute(group, "fit_tolerance").value_or(0.0);
  f.options_.fit_levels = static_cast<int>(file.int_attribute(group, "fit_levels").value_or(0));
  f.options_.near_radius_cells = file.double_attribute(group, "near_radius_cells").value_or(0.0);
  f.options_.seed = static_cast<std::uint64_t>(file.int_attribute(group, "seed").value_or(0));
  f.stats_.altitude_m = f.options_.altitude_m;
  f.stats_.surface_cell_m = f.options_.surface_cell_m;
  f.stats_.build_seconds = file.double_attribute(group, "build_seconds").value_or(0.0);
  f.stats_.kernel = file.string_attribute(group, "kernel").value_or("");
  if (!(f.cell_ > 0.0) || !(f.root_ > 0.0) || !std::isfinite(f.cell_) || !std::isfinite(f.root_) || f.depth_ < 0 || f.depth_ > 16 || f.options_.fit_degree < 2 ||
      f.options_.fit_degree > 8 || f.dims_[0] <= 0 || f.dims_[1] <= 0 || f.dims_[2] <= 0) {
    fail(group + ": corrupt cached-field attributes");
  }
  f.roots_ = file.read_int32(group + "/roots");
  f.tree_ = file.read_int32(group + "/tree");
  f.hermite_nodes_ = file.read_int32(group + "/hermite_nodes");
  f.hermite_uxyz_ = file.read_doubles(group + "/hermite_uxyz");
  f.nodes_ = file.read_doubles(group + "/nodes");
  f.fits_ = file.read_doubles(group + "/fits");
  f.fit_terms_ = (f.options_.fit_degree + 1) * (f.options_.fit_degree + 2) * (f.options_.fit_degree + 3) / 6;
  f.options_.far_degree = static_cast<int>(file.int_attribute(group, "far_degree").value_or(-1));
  f.far_radius_ = file.double_attribute(group, "far_radius_m").value_or(0.0);
  const auto far_centre = file.doubles_attribute(group, "far_centre_m");
  if (f.options_.far_degree < 0 || f.options_.far_degree > 11 || !far_centre || far_centre->size() != 3) {
    fail(group + ": corrupt multipole attributes");
  }
  f.far_centre_ = Eigen::Vector3d((*far_centre)[0], (*far_centre)[1], (*far_centre)[2]);
  if (f.options_.far_degree > 0) {
    f.far_coefficients_ = file.read_doubles(group + "/far_coefficients");
    const int L = f.options_.far_degree;
    if (f.far_coefficients_.size() != static_cast<std::size_t>((L + 1) * (L + 2) * (L + 3) / 6) || !(f.far_radius_ > 0.0)) {
      fail(group + ": corrupt multipole coefficients");
    }
  }
  // Validate every index so that a corrupt file cannot make a query read out of bounds.
  const auto roots = static_cast<std::int64_t>(f.dims_[0]) * f.dims_[1] * f.dims_[2];
  const auto hermite = static_cast<std::int64_t>(f.hermite_nodes_.size() / 8);
  const auto fits = static_cast<std::int64_t>(f.fits_.size() / static_cast<std::size_t>(f.fit_terms_));
  const auto nodes = static_cast<std::int64_t>(f.nodes_.size() / 8);
  bool ok = static_cast<std::int64_t>(f.roots_.size()) == roots && f.hermite_nodes_.size() % 8 == 0 &&
            f.hermite_uxyz_.size() == f.hermite_nodes_.size() && f.nodes_.size() % 8 == 0 &&
            f.fits_.size() % static_cast<std::size_t>(f.fit_terms_) == 0 && f.tree_.size() % 8 == 0;
  auto entry_ok = [&](std::int32_t e) {
    if (e == std::numeric_limits<std::int32_t>::min() || e == std::numeric_limits<std::int32_t>::min() + 1) return true;
    if (e >= 0) return static_cast<std::size_t>(e) + 8 <= f.tree_.size() && e % 8 == 0;
    const std::int64_t v = -1 - static_cast<std::int64_t>(e);
    return (v & 1) ? (v >> 1) < fits : (v >> 1) < hermite;
  };
  for (std::size_t i = 0; ok && i < f.roots_.size(); ++i) ok = entry_ok(f.roots_[i]);
  for (std::size_t i = 0; ok && i < f.tree_.size(); ++i) ok = entry_ok(f.tree_[i]);
  for (std::size_t i = 0; ok && i < f.hermite_nodes_.size(); ++i) ok = f.hermite_nodes_[i] >= 0 && f.hermite_nodes_[i] < nodes;
  if (!ok) fail(group + ": corrupt cached-field tables");
  check_tree(f.roots_, f.tree_, f.depth_, name, group);
  auto finite = [](const std::vector<double>& v) {
    return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
  };
  if (!finite(f.hermite_uxyz_) || !finite(f.nodes_) || !finite(f.fits_) || !finite(f.far_coefficients_) || !f.far_centre_.allFinite() ||
      !std::isfinite(f.far_radius_)) {
    fail(group + ": the cached-field tables hold non-finite values");
  }
  f.stats_.nodes = nodes;
  f.stats_.hermite_cells = hermite;
  f.stats_.fitted_cells = fits;
  f.stats_.bytes = static_cast<std::int64_t>(sizeof(std::int32_t) * (f.roots_.size() + f.tree_.size() + f.hermite_nodes_.size()) +
                                             sizeof(double) * (f.hermite_uxyz_.size() + f.nodes_.size() + f.fits_.size()));
  return f;
}

}  // namespace hopnav::dynamics
