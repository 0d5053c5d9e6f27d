#include "hopnav/rl/hop_dataset.hpp"

#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <fmt/format.h>

#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/core/hdf5_file.hpp"
#include "hopnav/core/random.hpp"
#include "hopnav/core/version.hpp"
#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/rl/scenario.hpp"
#include "hopnav/surface_features/body.hpp"

namespace hopnav::rl {

namespace {

// Version 2 (hopnav 0.3): friction, sliding, GM uncertainty, the max_bounces outcome, slide_m and the
// hop_physics record. Version 1 files were flown by other physics and are refused.
const core::FileFormat kFormat{"hopnav-hop-samples", 2, "sample file", " (re-run hopnav sample)"};

std::vector<double> cumulative_weights(const surface_features::SurfaceData& data, double flat_bias_deg,
                                       const std::vector<RegionWeight>& regions) {
  const mesh::TriMesh& m = data.mesh;
  Eigen::MatrixX3d n;
  Eigen::VectorXd area;
  mesh::face_normals_and_areas(m, n, area);
  std::vector<double> c(static_cast<std::size_t>(m.num_faces()));
  double total = 0.0;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    double w = area(f);
    if (flat_bias_deg > 0.0) {
      const double slope = (data.slope.slope_deg(m.faces(f, 0)) + data.slope.slope_deg(m.faces(f, 1)) + data.slope.slope_deg(m.faces(f, 2))) / 3.0;
      w *= std::exp(-slope / flat_bias_deg);
    }
    if (!regions.empty()) {
      const Eigen::Vector3d at = mesh::face_centroid(m, f);
      for (const RegionWeight& r : regions) {
        if ((at - r.centre).norm() <= r.radius_m) w *= r.weight;
      }
    }
    c[static_cast<std::size_t>(f)] = total += w;
  }
  if (!(total > 0.0)) throw InputError("--region", "the region weights leave no surface to start from");
  return c;
}

std::string chunk_name(std::int64_t k) {
  char b[32];
  std::snprintf(b, sizeof b, "chunk_%08lld.h5", static_cast<long long>(k));
  return b;
}

void write_samples(core::H5File& f, const HopSamples& s) {
  core::write_matrix(f, "/samples/start", s.start);
  core::write_matrix(f, "/samples/start_facet", s.start_facet);
  core::write_matrix(f, "/samples/action", s.action);
  core::write_matrix(f, "/samples/psi_deg", s.psi_deg);
  core::write_matrix(f, "/samples/speed_m_s", s.speed_m_s);
  core::write_matrix(f, "/samples/end", s.end);
  core::write_matrix(f, "/samples/end_facet", s.end_facet);
  core::write_matrix(f, "/samples/time_s", s.time_s);
  core::write_matrix(f, "/samples/bounces", s.bounces);
  core::write_matrix(f, "/samples/outcome", s.outcome);
  core::write_matrix(f, "/samples/slide_m", s.slide_m);
  f.write("/samples/contact_offsets", s.contact_offsets.data(), {s.contact_offsets.size()});
  core::write_matrix(f, "/samples/contacts", s.contacts);
}

template <class M, class T>
void read_into(const std::string& name, Eigen::Index rows, Eigen::Index cols, const std::vector<T>& v, M& out, const std::string& file) {
  if (static_cast<Eigen::Index>(v.size()) != rows * cols) throw InputError(file, name + " has the wrong size");
  out.resize(rows, cols);
  std::copy(v.begin(), v.end(), out.data());
}

HopSamples read_sample_file(const std::filesystem::path& path) {
  const std::string file = path.string();
  const core::H5File f(path, core::H5File::Mode::read);
  core::check_format(f, kFormat);
  HopSamples s;
  std::vector<std::uint64_t> shape;
  const auto start = f.read_doubles("/samples/start", &shape);
  if (shape.size() != 2 || shape[1] != 3) throw InputError(file, "/samples/start has the wrong shape");
  const auto n = static_cast<Eigen::Index>(shape[0]);
  read_into("/samples/start", n, 3, start, s.start, file);
  read_into("/samples/end", n, 3, f.read_doubles("/samples/end"), s.end, file);
  read_into("/samples/start_facet", n, 1, f.read_int32("/samples/start_facet"), s.start_facet, file);
  read_into("/samples/end_facet", n, 1, f.read_int32("/samples/end_facet"), s.end_facet, file);
  read_into("/samples/action", n, 1, f.read_int32("/samples/action"), s.action, file);
  read_into("/samples/bounces", n, 1, f.read_int32("/samples/bounces"), s.bounces, file);
  read_into("/samples/psi_deg", n, 1, f.read_doubles("/samples/psi_deg"), s.psi_deg, file);
  read_into("/samples/speed_m_s", n, 1, f.read_doubles("/samples/speed_m_s"), s.speed_m_s, file);
  read_into("/samples/time_s", n, 1, f.read_doubles("/samples/time_s"), s.time_s, file);
  read_into("/samples/outcome", n, 1, f.read_uint8("/samples/outcome"), s.outcome, file);
  read_into("/samples/slide_m", n, 1, f.read_doubles("/samples/slide_m"), s.slide_m, file);
  s.contact_offsets = f.read_int64("/samples/contact_offsets");
  std::vector<std::uint64_t> cshape;
  const auto contacts = f.read_doubles("/samples/contacts", &cshape);
  if (static_cast<Eigen::Index>(s.contact_offsets.size()) != n + 1 || s.contact_offsets.front() != 0 || cshape.size() != 2 ||
      static_cast<std::int64_t>(cshape[0]) != s.contact_offsets.back() || !std::is_sorted(s.contact_offsets.begin(), s.contact_offsets.end())) {
    throw InputError(file, "contact offsets and contacts disagree");
  }
  read_into("/samples/contacts", static_cast<Eigen::Index>(cshape[0]), 3, contacts, s.contacts, file);
  return s;
}

HopSamples concatenate(const std::vector<HopSamples>& parts) {
  HopSamples out;
  Eigen::Index n = 0, c = 0;
  for (const auto& p : parts) {
    n += p.rows();
    c += p.contacts.rows();
  }
  out.resize(n, c);
  out.contact_offsets.assign(1, 0);
  Eigen::Index r = 0, k = 0;
  for (const auto& p : parts) {
    const Eigen::Index m = p.rows();
    out.start.middleRows(r, m) = p.start;
    out.end.middleRows(r, m) = p.end;
    out.start_facet.segment(r, m) = p.start_facet;
    out.end_facet.segment(r, m) = p.end_facet;
    out.action.segment(r, m) = p.action;
    out.bounces.segment(r, m) = p.bounces;
    out.psi_deg.segment(r, m) = p.psi_deg;
    out.speed_m_s.segment(r, m) = p.speed_m_s;
    out.time_s.segment(r, m) = p.time_s;
    out.outcome.segment(r, m) = p.outcome;
    out.slide_m.segment(r, m) = p.slide_m;
    out.contacts.middleRows(k, p.contacts.rows()) = p.contacts;
    for (std::size_t i = 1; i < p.contact_offsets.size(); ++i) out.contact_offsets.push_back(k + p.contact_offsets[i]);
    r += m;
    k += p.contacts.rows();
  }
  return out;
}

}  // namespace

std::vector<RegionWeight> focus_regions(const mesh::TriMesh& mesh, const std::vector<Eigen::Vector3d>& centres, const std::vector<double>& radii_m,
                                        double share) {
  if (centres.size() != radii_m.size()) throw InputError("focus regions", "one radius per centre");
  if (!(share >= 0.0) || !std::isfinite(share)) throw InputError("focus regions", "the share must be finite and non-negative");
  std::vector<RegionWeight> balls;
  if (share == 0.0) return balls;
  Eigen::MatrixX3d n;
  Eigen::VectorXd area;
  mesh::face_normals_and_areas(mesh, n, area);
  std::vector<double> inside;  // each ball's area
  for (std::size_t k = 0; k < centres.size(); ++k) {
    if (!centres[k].allFinite() || !(radii_m[k] > 0.0) || !std::isfinite(radii_m[k])) {
      throw InputError("focus regions", "a ball needs a finite centre and a positive radius");
    }
    // A start inside an earlier ball is focused by it (the demo's scenarios share starts).
    const bool covered = std::any_of(balls.begin(), balls.end(), [&](const RegionWeight& b) { return (b.centre - centres[k]).norm() <= b.radius_m; });
    if (covered) continue;
    double a = 0.0;
    for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
      if ((mesh::face_centroid(mesh, f) - centres[k]).norm() <= radii_m[k]) a += area(f);
    }
    if (!(a > 0.0)) continue;
    balls.push_back({centres[k], radii_m[k], 1.0});
    inside.push_back(a);
  }
  if (!(share * static_cast<double>(balls.size()) < 1.0)) {
    throw InputError("focus regions", fmt::format("a share of {:g} for each of {} balls leaves nothing for the rest of the surface", share, balls.size()));
  }
  // Each weighted ball's area w a is `share` of the weighted total T = U + Σ w a, where U is the
  // area at weight 1 (outside every ball, and inside the balls that already hold `share`):
  // T = U / (1 − k share) and w = share T / a over the k weighted balls. A ball whose w would be
  // below 1 stays at 1 and joins U; repeated until none does.
  std::vector<bool> weighted(balls.size(), true);
  for (bool changed = true; changed;) {
    changed = false;
    double unit = area.sum(), k = 0.0;
    for (std::size_t j = 0; j < balls.size(); ++j) {
      if (weighted[j]) {
        unit -= inside[j];
        k += 1.0;
      }
    }
    const double total = unit / (1.0 - share * k);
    for (std::size_t j = 0; j < balls.size(); ++j) {
      if (!weighted[j]) continue;
      balls[j].weight = share * total / inside[j];
      if (balls[j].weight < 1.0) {
        balls[j].weight = 1.0;
        weighted[j] = false;
        changed = true;
      }
    }
  }
  return balls;
}

std::vector<RegionWeight> focus_regions(const mesh::TriMesh& mesh, const std::vector<Scenario>& scenarios, double share, FocusSites sites) {
  std::vector<Eigen::Vector3d> centres;
  std::vector<double> radii;
  for (const Scenario& s : scenarios) {
    if (s.goals.empty()) continue;
    centres.push_back(s.start);
    radii.push_back(3.0 * s.goals.front().radius_m);
  }
  if (sites == FocusSites::starts_and_goals) {
    // After every start, so that 0.11's start balls come first (a goal on a start ball is focused by it).
    for (const Scenario& s : scenarios) {
      for (const surface_features::Site& g : s.goals) {
        centres.push_back(g.centre);
        radii.push_back(3.0 * s.goals.front().radius_m);
      }
    }
  }
  return focus_regions(mesh, centres, radii, share);
}

const char* focus_sites_name(FocusSites sites) { return sites == FocusSites::starts ? "starts" : "starts+goals"; }

FocusSites parse_focus_sites(const std::string& text) {
  if (text == "starts") return FocusSites::starts;
  if (text == "starts+goals") return FocusSites::starts_and_goals;
  throw InputError("focus sites", "'" + text + "': expected starts or starts+goals");
}

void HopSamples::resize(Eigen::Index samples, Eigen::Index contact_rows) {
  start.resize(samples, 3);
  end.resize(samples, 3);
  start_facet.resize(samples);
  end_facet.resize(samples);
  action.resize(samples);
  bounces.resize(samples);
  psi_deg.resize(samples);
  speed_m_s.resize(samples);
  time_s.resize(samples);
  outcome.resize(samples);
  slide_m.resize(samples);
  contacts.resize(contact_rows, 3);
}

ActionGrid default_action_grid(const surface_features::SurfaceData& data, int headings, int speeds) {
  if (headings < 1 || speeds < 1) throw InputError("actions", "headings and speeds must be positive");
  if (data.slope.geopotential.size() == 0) throw InputError("actions", "the body has no geopotential");
  ActionGrid g;
  g.headings = headings;
  g.speeds = speeds;
  const double escape = std::sqrt(2.0 * data.slope.geopotential.mean());
  g.v_min_m_s = 0.05 * escape;
  g.v_max_m_s = 0.8 * escape;
  return g;
}

HopSamples simulate_samples(const dynamics::HopSimulator& sim, const surface_features::SurfaceData& data, const ActionGrid& grid,
                            const SampleOptions& options, std::int64_t first, std::int64_t count) {
  for (const RegionWeight& r : options.regions) {
    if (!r.centre.allFinite() || !(r.radius_m > 0.0) || !std::isfinite(r.radius_m) || !(r.weight >= 0.0) || !std::isfinite(r.weight)) {
      throw InputError("--region", "a region needs a finite centre, a positive radius and a non-negative weight");
    }
  }
  const std::vector<double> cumulative = cumulative_weights(data, options.flat_bias_deg, options.regions);
  const mesh::TriMesh& m = data.mesh;
  const auto n = static_cast<Eigen::Index>(count);
  HopSamples s;
  s.resize(n, 0);
  std::vector<dynamics::HopResult> results(static_cast<std::size_t>(n));
  tbb::parallel_for(Eigen::Index{0}, n, [&](Eigen::Index j) {
    const auto i = static_cast<std::uint64_t>(first + j);
    core::Rng rng(options.seed ^ core::stream_tag::kSampleStart, i);
    const double pick = rng.uniform() * cumulative.back();
    const auto f = static_cast<Eigen::Index>(std::min<std::ptrdiff_t>(
        std::lower_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin(), static_cast<std::ptrdiff_t>(cumulative.size()) - 1));
    double u = rng.uniform(), v = rng.uniform();
    if (u + v > 1.0) {
      u = 1.0 - u;
      v = 1.0 - v;
    }
    const Eigen::Vector3d a = m.vertices.row(m.faces(f, 0)), b = m.vertices.row(m.faces(f, 1)), c = m.vertices.row(m.faces(f, 2));
    const dynamics::RestPoint start = sim.rest_point_near(a + u * (b - a) + v * (c - a));
    const int action = static_cast<int>(rng.below(static_cast<std::uint64_t>(grid.size())));
    dynamics::HopResult r = sim.hop(start, grid.psi_deg(action), grid.speed_m_s(action), options.seed, i);
    s.start.row(j) = start.surface.transpose();
    s.start_facet(j) = start.facet;
    s.action(j) = action;
    s.psi_deg(j) = r.psi_deg;
    s.speed_m_s(j) = r.speed_m_s;
    s.end.row(j) = r.rest.surface.transpose();
    s.end_facet(j) = r.rest.facet;
    s.time_s(j) = r.time_s;
    s.bounces(j) = r.bounces;
    s.outcome(j) = static_cast<std::uint8_t>(r.outcome);
    s.slide_m(j) = r.slide_m;
    results[static_cast<std::size_t>(j)] = std::move(r);
  });
  s.contact_offsets.assign(1, 0);
  for (const auto& r : results) s.contact_offsets.push_back(s.contact_offsets.back() + r.contacts.rows());
  s.contacts.resize(s.contact_offsets.back(), 3);
  for (std::size_t j = 0; j < results.size(); ++j) {
    s.contacts.middleRows(s.contact_offsets[j], results[j].contacts.rows()) = results[j].contacts;
  }
  return s;
}

bool run_sampling(const dynamics::HopSimulator& sim, const surface_features::SurfaceData& data, const ActionGrid& grid,
                  const SampleOptions& options, const std::filesystem::path& out, bool resume,
                  const std::vector<std::pair<std::string, std::string>>& attributes, const SampleProgress& progress) {
  if (options.count < 1 || options.chunk < 1) throw InputError("--n", "sample and chunk counts must be positive");
  if (options.ranks < 1 || options.rank < 0 || options.rank >= options.ranks) throw InputError("sampling", "bad rank");
  const std::filesystem::path parts = out.string() + ".parts";
  std::error_code ec;
  if (!resume && options.ranks == 1) std::filesystem::remove_all(parts, ec);
  std::filesystem::create_directories(parts, ec);
  if (ec) throw InputError(parts.string(), "cannot create the chunk folder: " + ec.message());
  const std::int64_t chunks = (options.count + options.chunk - 1) / options.chunk;
  // What a chunk must have been made with to be reused (ostringstream: GCC 12 misreports long
  // std::string + chains under -Werror=restrict).
  std::ostringstream describe;
  describe.precision(17);
  describe << options.seed << '/' << options.count << '/' << options.chunk << '/' << mesh::mesh_digest(data.mesh) << '/' << options.flat_bias_deg
      << '/' << grid.headings << 'x' << grid.speeds << '/' << grid.v_min_m_s << '/' << grid.v_max_m_s;
  for (const RegionWeight& r : options.regions) {
    describe << '/' << r.centre(0) << ',' << r.centre(1) << ',' << r.centre(2) << ',' << r.radius_m << ',' << r.weight;
  }
  describe << '/' << dynamics::describe(sim.options());
  const std::string run_key = describe.str();
  std::vector<HopSamples> done(static_cast<std::size_t>(chunks));
  std::vector<char> have(static_cast<std::size_t>(chunks), 0);
  std::int64_t finished = 0;
  for (std::int64_t k = 0; k < chunks && resume; ++k) {
    if (k % options.ranks != options.rank) continue;
    const auto file = parts / chunk_name(k);
    if (!std::filesystem::exists(file)) continue;
    std::string key;
    try {
      const core::H5File f(file, core::H5File::Mode::read);
      key = f.string_attribute("/", "run").value_or("");
      if (key == run_key) done[static_cast<std::size_t>(k)] = read_sample_file(file);
    } catch (const Error&) {
      continue;  // unreadable (cut short by a crash): simulated again
    }
    if (key != run_key) {
      throw InputError(file.string(), "belongs to another run (seed, count, chunk, body or hop physics differ); start without --resume");
    }
    have[static_cast<std::size_t>(k)] = 1;
    finished += done[static_cast<std::size_t>(k)].rows();
  }
  if (progress) progress(finished, options.count);
  for (std::int64_t k = 0; k < chunks; ++k) {
    if (have[static_cast<std::size_t>(k)] || k % options.ranks != options.rank) continue;
    const std::int64_t first = k * options.chunk, count = std::min(options.chunk, options.count - first);
    HopSamples s = simulate_samples(sim, data, grid, options, first, count);
    core::AtomicFile file(parts / chunk_name(k));
    {
      core::H5File f(file.temp_path(), core::H5File::Mode::create);
      core::stamp_format(f, kFormat);
      f.set_attribute("/", "run", run_key);
      f.set_attribute("/", "first_sample", first);
      write_samples(f, s);
    }
    file.commit();
    finished += count;
    done[static_cast<std::size_t>(k)] = std::move(s);
    if (progress) progress(finished, options.count);
  }
  if (options.ranks > 1) return false;  // one share of a distributed run: a later run with ranks = 1 merges
  const HopSamples all = concatenate(done);
  core::AtomicFile file(out);
  {
    core::H5File f(file.temp_path(), core::H5File::Mode::create);
    core::stamp_format(f, kFormat);
    f.set_attribute("/", "seed", static_cast<std::int64_t>(options.seed));
    f.set_attribute("/", "count", options.count);
    f.set_attribute("/", "body_digest", mesh::mesh_digest(data.mesh));
    f.set_attribute("/", "headings", static_cast<std::int64_t>(grid.headings));
    f.set_attribute("/", "speeds", static_cast<std::int64_t>(grid.speeds));
    f.set_attribute("/", "v_min_m_s", grid.v_min_m_s);
    f.set_attribute("/", "v_max_m_s", grid.v_max_m_s);
    f.set_attribute("/", "flat_bias_deg", options.flat_bias_deg);
    f.set_attribute("/", "hop_physics", dynamics::describe(sim.options()));
    std::vector<double> regions;
    for (const RegionWeight& r : options.regions) regions.insert(regions.end(), {r.centre(0), r.centre(1), r.centre(2), r.radius_m, r.weight});
    if (!regions.empty()) f.set_attribute("/", "regions_xyz_radius_weight", regions);
    for (const auto& [key, value] : attributes) f.set_attribute("/", key, value);
    write_samples(f, all);
  }
  file.commit();
  std::filesystem::remove_all(parts, ec);
  return true;
}

HopSamples read_samples(const std::filesystem::path& path) { return read_sample_file(path); }

ActionGrid checked_action_grid(std::int64_t headings, std::int64_t speeds, double v_min_m_s, double v_max_m_s, const std::string& file) {
  if (headings < 1 || headings > 360 || speeds < 1 || speeds > 1000 || !std::isfinite(v_min_m_s) || !std::isfinite(v_max_m_s) || v_min_m_s < 0.0 ||
      v_min_m_s > v_max_m_s) {
    throw InputError(file, "bad action grid attributes (headings 1-360, speeds 1-1000, 0 <= v_min <= v_max)");
  }
  ActionGrid grid;
  grid.headings = static_cast<int>(headings);
  grid.speeds = static_cast<int>(speeds);
  grid.v_min_m_s = v_min_m_s;
  grid.v_max_m_s = v_max_m_s;
  return grid;
}

SampleFileInfo read_sample_info(const std::filesystem::path& path) {
  const std::string file = path.string();
  const core::H5File f(path, core::H5File::Mode::read);
  core::check_format(f, kFormat);
  const auto headings = f.int_attribute("/", "headings"), speeds = f.int_attribute("/", "speeds"), seed = f.int_attribute("/", "seed"),
             count = f.int_attribute("/", "count");
  const auto v_min = f.double_attribute("/", "v_min_m_s"), v_max = f.double_attribute("/", "v_max_m_s");
  const auto digest = f.string_attribute("/", "body_digest");
  if (!headings || !speeds || !seed || !count || !v_min || !v_max || !digest) {
    throw InputError(file, "sample file lacks its action grid, seed or body digest (not written by a complete run)");
  }
  SampleFileInfo info;
  info.grid = checked_action_grid(*headings, *speeds, *v_min, *v_max, file);
  info.seed = static_cast<std::uint64_t>(*seed);
  info.count = *count;
  info.body_digest = *digest;
  info.body_physics = f.string_attribute("/", "body_physics").value_or("");
  info.hop_physics = f.string_attribute("/", "hop_physics").value_or("");
  if (info.hop_physics.empty()) throw InputError(file, "records no hop_physics (re-run hopnav sample)");
  dynamics::parse_hop_options(info.hop_physics, file);  // checked here, once, with the file's name
  return info;
}

void validate_samples(const HopSamples& s, const ActionGrid& grid, const std::string& file) {
  if (s.rows() == 0) throw InputError(file, "holds no samples");
  if (s.action.minCoeff() < 0 || s.action.maxCoeff() >= grid.size()) throw InputError(file, "an action lies outside the file's action grid");
  if (s.outcome.maxCoeff() > 3) throw InputError(file, "an outcome is not 0 (settled), 1 (escaped), 2 (timeout) or 3 (max_bounces)");
  if (!s.start.allFinite() || !s.end.allFinite() || !s.time_s.allFinite() || (s.time_s.array() < 0.0).any() || !s.slide_m.allFinite() ||
      (s.slide_m.array() < 0.0).any()) {
    throw InputError(file, "non-finite positions or negative times");
  }
}

std::vector<std::pair<std::string, std::string>> sample_attributes(const surface_features::Body& body, const std::string& body_file,
                                                                   const dynamics::HopSimulator& sim) {
  const surface_features::BodyParameters& p = body.parameters();
  const dynamics::HopOptions& h = sim.options();
  auto num = [](double x) { return fmt::format("{:.17g}", x); };
  return {{"body_file", body_file}, {"body_source", p.source_file}, {"body_physics", surface_features::body_physics(p)},
          {"density_kg_m3", num(p.density_kg_m3)}, {"G", num(p.G)}, {"period_s", num(p.period_s)},
          {"gravity", body.cached_field() ? "cached field" : "exact polyhedron"}, {"elevation_deg", num(h.elevation_deg)},
          {"sigma_psi_deg", num(h.sigma_psi_deg)}, {"sigma_elevation_deg", num(h.sigma_elevation_deg)}, {"sigma_speed_rel", num(h.sigma_speed_rel)},
          {"restitution_normal", num(h.restitution_normal_min) + " " + num(h.restitution_normal_max)},
          {"restitution_tangent", num(h.restitution_tangent_min) + " " + num(h.restitution_tangent_max)},
          {"normal_tilt_sigma_deg", num(h.normal_tilt_sigma_deg)}, {"rest_speed_m_s", num(h.rest_speed_m_s)},
          {"max_bounces", std::to_string(h.max_bounces)}, {"max_time_s", num(h.max_time_s)}, {"escape_radius_m", num(sim.escape_radius())},
          {"launch_height_m", num(h.launch_height_m)}, {"normal_smoothing_m", num(h.normal_smoothing_m)},
          {"friction_coefficient", num(h.friction_coefficient)}, {"gm_sigma_rel", num(h.gm_sigma_rel)}};
}

}  // namespace hopnav::rl
