#pragma once
/// The pictures researchers judge a policy by: value maps on the body (the reference work's
/// Fig. 5), noisy hops from one state (Fig. 4) and sites on the geopotential (Fig. 6), ray-traced
/// with viz::render and labelled with a colour bar.
#include "hopnav/core/matrix_types.hpp"
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "hopnav/viz/render.hpp"
#include "hopnav/rl/scenario.hpp"
#include "hopnav/rl/value_maps.hpp"

namespace hopnav::rl {

/// Where the camera is and what it draws.
struct ViewOptions {
  double azimuth_deg = 45.0, elevation_deg = 25.0;  ///< see viz::orbit_camera
  double distance_factor = 1.05;
  double vertical_fov_deg = 30.0;
  int width = 800, height = 600;                    ///< per panel [px]
  bool shadows = false;
  Eigen::Vector3d light_direction = Eigen::Vector3d::Zero();  ///< zero: headlight
  viz::Colormap colormap = viz::Colormap::viridis;
};

/// Kept for one release: every module now names n×3 rows hopnav::Points3 (core/matrix_types.hpp).
using PathRows [[deprecated("use hopnav::Points3")]] = Points3;

/// Reads paths written by `hopnav simulate --out FILE.csv` (header run,t,x,y,z): one PathRows per
/// run, in run order. Throws InputError naming the file for a bad header, row or number.
std::vector<Points3> load_paths_csv(const std::filesystem::path& path);

/// Goals (green) and hazards (red) as rings of their radius, the start as a small white ring;
/// ring width scales with the body (`body_radius_m`).
std::vector<viz::SurfaceRing> scenario_rings(const Scenario& scenario, double body_radius_m);

/// Azimuth and elevation [deg] of the direction from `centre` to `p` (for a view toward a site).
void view_toward(const Eigen::Vector3d& p, const Eigen::Vector3d& centre, double& azimuth_deg, double& elevation_deg);

/// Centre (bounding-box middle) and radius (farthest vertex from it) of a mesh [m].
void bounding_sphere(const mesh::TriMesh& mesh, Eigen::Vector3d& centre, double& radius_m);

/// One panel per field, side by side, each with its title above; one colour bar for the first
/// field's range and label on the right (pass fields sharing a range). Paths are drawn as lines
/// with their end points as dots, hidden parts faint.
viz::Image panels_figure(const raycast::Scene& scene, const std::vector<DisplayField>& fields, const std::vector<std::string>& titles,
                             const std::vector<viz::SurfaceRing>& rings, const std::vector<Points3>& paths, const ViewOptions& view);

/// Fig. 5: the value map after the policy file's θ snapshots at `iterations` (those the file
/// holds; InputError listing them otherwise), on a shared [0, 1] scale.
viz::Image convergence_figure(const raycast::Scene& scene, const surface_features::FeatureMap& features, const PolicyFile& policy,
                                  const std::vector<int>& iterations, const std::vector<viz::SurfaceRing>& rings,
                                  const ViewOptions& view);

}  // namespace hopnav::rl
