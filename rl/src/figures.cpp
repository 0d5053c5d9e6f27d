#include "hopnav/rl/figures.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include <fmt/format.h>

#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"

namespace hopnav::rl {

std::vector<Points3> load_paths_csv(const std::filesystem::path& path) {
  const std::string text = core::read_file(path);
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  line.erase(std::remove_if(line.begin(), line.end(), [](unsigned char c) { return std::isspace(c); }), line.end());
  if (line != "run,t,x,y,z") throw InputError(path.string(), "expected the header run,t,x,y,z (hopnav simulate --out FILE.csv)");
  std::vector<std::vector<Eigen::Vector3d>> runs;
  long row = 1;
  const auto lines = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
  while (std::getline(in, line)) {
    ++row;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    double v[5];
    std::istringstream ls(line);
    for (int k = 0; k < 5; ++k) {
      std::string cell;
      if (!std::getline(ls, cell, ',')) throw InputError(path.string(), "line " + std::to_string(row) + ": expected 5 columns");
      char* end = nullptr;
      v[k] = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str() || *end != '\0' || !std::isfinite(v[k])) {
        throw InputError(path.string(), "line " + std::to_string(row) + ": bad number '" + cell + "'");
      }
    }
    // Runs are numbered from 0 without gaps larger than the file could fill.
    if (v[0] < 0.0 || v[0] != std::floor(v[0]) || v[0] > static_cast<double>(lines)) {
      throw InputError(path.string(), "line " + std::to_string(row) + ": bad run index");
    }
    const auto run = static_cast<std::size_t>(v[0]);
    if (run >= runs.size()) runs.resize(run + 1);
    runs[run].emplace_back(v[2], v[3], v[4]);
  }
  if (runs.empty()) throw InputError(path.string(), "no path rows");
  std::vector<Points3> out;
  for (const auto& r : runs) {
    Points3 p(static_cast<Eigen::Index>(r.size()), 3);
    for (std::size_t k = 0; k < r.size(); ++k) p.row(static_cast<Eigen::Index>(k)) = r[k].transpose();
    out.push_back(std::move(p));
  }
  return out;
}

std::vector<viz::SurfaceRing> scenario_rings(const Scenario& scenario, double body_radius_m) {
  const double width = 0.012 * body_radius_m;
  std::vector<viz::SurfaceRing> rings;
  for (const auto& g : scenario.goals) rings.push_back({g.centre, g.radius_m, width, viz::Rgb(0.1f, 0.85f, 0.2f), 0.25f});
  for (const auto& h : scenario.hazards) rings.push_back({h.centre, h.radius_m, width, viz::Rgb(0.9f, 0.1f, 0.1f), 0.25f});
  rings.push_back({scenario.start, 0.02 * body_radius_m, width, viz::Rgb(1.0f, 1.0f, 1.0f), 0.8f});
  return rings;
}

void view_toward(const Eigen::Vector3d& p, const Eigen::Vector3d& centre, double& azimuth_deg, double& elevation_deg) {
  const Eigen::Vector3d d = (p - centre).normalized();
  azimuth_deg = std::atan2(d.y(), d.x()) * 180.0 / std::numbers::pi;
  elevation_deg = std::asin(std::clamp(d.z(), -1.0, 1.0)) * 180.0 / std::numbers::pi;
}

void bounding_sphere(const mesh::TriMesh& mesh, Eigen::Vector3d& centre, double& radius_m) {
  centre = 0.5 * (mesh.vertices.colwise().minCoeff() + mesh.vertices.colwise().maxCoeff()).transpose();
  radius_m = (mesh.vertices.rowwise() - centre.transpose()).rowwise().norm().maxCoeff();
}

namespace {

Eigen::MatrixX3f vertex_colours(const DisplayField& field, viz::Colormap map) {
  Eigen::MatrixX3f c(field.values.size(), 3);
  for (Eigen::Index i = 0; i < field.values.size(); ++i) c.row(i) = viz::colour_at(map, field.range.place(field.values(i))).transpose();
  return c;
}

}  // namespace

viz::Image panels_figure(const raycast::Scene& scene, const std::vector<DisplayField>& fields, const std::vector<std::string>& titles,
                             const std::vector<viz::SurfaceRing>& rings, const std::vector<Points3>& paths, const ViewOptions& view) {
  if (fields.empty() || titles.size() != fields.size()) throw InputError("figure", "one title per panel needed");
  Eigen::Vector3d centre;
  double radius = 0.0;
  bounding_sphere(scene.mesh(), centre, radius);
  const viz::Camera camera =
      viz::orbit_camera(centre, radius, view.azimuth_deg, view.elevation_deg, view.distance_factor, view.vertical_fov_deg);
  viz::RenderOptions ro;
  ro.width = view.width;
  ro.height = view.height;
  ro.shadows = view.shadows;
  ro.light_direction = view.light_direction;
  const int scale = std::max(2, view.height / 300);
  const int top = 14 * scale + 12, bar_margin = 40 * scale + 90;
  viz::Image figure(view.width * static_cast<int>(fields.size()) + bar_margin, view.height + top + 8);
  const viz::Rgb ink(0.1f, 0.1f, 0.1f);
  for (std::size_t p = 0; p < fields.size(); ++p) {
    viz::Frame frame = viz::render(scene, camera, vertex_colours(fields[p], view.colormap), rings, ro);
    for (const Points3& path : paths) {
      viz::draw_polyline(frame, path, viz::Rgb(1.0f, 0.45f, 0.0f), std::max(1.5, view.height / 300.0), 0.01 * radius);
      if (path.rows() > 0) {
        const Eigen::Vector3d end = viz::project(frame, path.row(path.rows() - 1).transpose());
        if (end.z() > 0.0) viz::fill_disc(frame.image, end.x(), end.y(), 2.5 * scale, viz::Rgb(0.85f, 0.1f, 0.1f));
      }
    }
    const int x0 = view.width * static_cast<int>(p);
    viz::paste(figure, frame.image, x0, top);
    const int title_scale = viz::text_size(titles[p], scale).x() <= view.width - 8 ? scale : std::max(1, scale - 1);
    const Eigen::Vector2i size = viz::text_size(titles[p], title_scale);
    viz::draw_text(figure, x0 + std::max(4, (view.width - size.x()) / 2), 6, titles[p], ink, title_scale);
  }
  const int bar_h = view.height * 2 / 3;
  viz::draw_colour_bar(figure, view.width * static_cast<int>(fields.size()) + 12 * scale, top + (view.height - bar_h) / 2 + 10 * scale,
                           14 * scale, bar_h, view.colormap, fields[0].range, "", scale);
  // The label goes above the bar, wrapped at word boundaries to the margin's width.
  const int label_scale = std::max(1, scale - 1), bx = view.width * static_cast<int>(fields.size()) + 4;
  std::string wrapped, line, word;
  for (std::istringstream words(fields[0].label); words >> word;) {
    const std::string longer = line.empty() ? word : line + " " + word;
    if (!line.empty() && viz::text_size(longer, label_scale).x() > bar_margin - 8) {
      wrapped += line + "\n";
      line = word;
    } else {
      line = longer;
    }
  }
  wrapped += line;
  const int label_h = viz::text_size(wrapped, label_scale).y();
  viz::draw_text(figure, bx, top + (view.height - bar_h) / 2 - label_h, wrapped, ink, label_scale);
  return figure;
}

viz::Image convergence_figure(const raycast::Scene& scene, const surface_features::FeatureMap& features, const PolicyFile& policy,
                                  const std::vector<int>& iterations, const std::vector<viz::SurfaceRing>& rings,
                                  const ViewOptions& view) {
  std::vector<DisplayField> fields;
  std::vector<std::string> titles;
  const Eigen::MatrixXd phi = features.at_vertices();  // once for every snapshot
  for (const int it : iterations) {
    const auto k = std::find(policy.snapshot_iterations.begin(), policy.snapshot_iterations.end(), it);
    if (k == policy.snapshot_iterations.end()) {
      std::string held;
      for (const int s : policy.snapshot_iterations) held += (held.empty() ? "" : ", ") + std::to_string(s);
      throw InputError("--iterations", "the policy file holds no value after iteration " + std::to_string(it) + " (it has " + held + ")");
    }
    DisplayField f;
    Eigen::VectorXi best;
    vertex_values(phi, policy.snapshots[static_cast<std::size_t>(k - policy.snapshot_iterations.begin())], f.values, best);
    f.key = "value";
    f.label = "value V = max_a Q";
    f.range = {0.0, 1.0};
    fields.push_back(std::move(f));
    titles.push_back("iteration " + std::to_string(it));
  }
  return panels_figure(scene, fields, titles, rings, {}, view);
}

}  // namespace hopnav::rl
