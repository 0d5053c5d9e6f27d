#pragma once
/// Ray-traced pictures of a body (Embree primary rays through the Scene): per-vertex colours,
/// Lambert shading with ambient, optional shadows, rings drawn on the surface and polylines
/// overlaid with depth testing. Deterministic: every pixel is a pure function of the inputs.
#include <Eigen/Core>
#include <vector>

#include "hopnav/viz/image.hpp"
#include "hopnav/raycast/scene.hpp"

namespace hopnav::viz {

/// A pinhole camera in the body frame [m].
struct Camera {
  Eigen::Vector3d eye = Eigen::Vector3d(0.0, 0.0, 10.0);
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();  ///< need not be orthogonal to the view direction
  double vertical_fov_deg = 30.0;
};

/// A camera looking at `centre` from azimuth [deg, from +x toward +y about +z] and elevation [deg,
/// above the xy plane], at `distance_factor` × the distance at which a sphere of `radius_m` just
/// fills the vertical field of view. Up is +z (+y when looking along ±z).
Camera orbit_camera(const Eigen::Vector3d& centre, double radius_m, double azimuth_deg, double elevation_deg,
                    double distance_factor = 1.1, double vertical_fov_deg = 30.0);

/// Named views: "+x", "-x", "+y", "-y", "+z", "-z" (looking from that side) and "iso"; returns
/// false for an unknown name.
bool named_view(const std::string& name, double& azimuth_deg, double& elevation_deg);

struct RenderOptions {
  int width = 960, height = 720;  ///< [px]
  double ambient = 0.15;          ///< shade = ambient + (1 − ambient)·max(0, n·l)
  /// Direction toward the light (body frame); zero: a headlight from the camera.
  Eigen::Vector3d light_direction = Eigen::Vector3d::Zero();
  bool shadows = false;           ///< shadow rays toward a directional light
  Rgb background = Rgb(1.0f, 1.0f, 1.0f);
};

/// A circle drawn on the surface: points whose distance to `centre` [m] is within `width_m` / 2 of
/// `radius_m` are painted `colour` (lightly shaded, so that it reads on dark and bright ground), and
/// the interior is tinted with it when `fill` > 0.
struct SurfaceRing {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius_m = 1.0, width_m = 1.0;
  Rgb colour = Rgb(1.0f, 0.0f, 0.0f);
  float fill = 0.0f;  ///< blend of the colour into the interior, 0–1
};

/// A rendered frame with what each pixel saw (for overlays and tests).
struct Frame {
  Image image;
  std::vector<float> depth;  ///< distance along the ray [m]; +inf for background
  std::vector<int> face;     ///< face hit, −1 for background
  Camera camera;
};

/// Renders the scene's mesh coloured by `vertex_colour` (one sRGB row per vertex, interpolated
/// barycentrically; empty: light grey). Parallel over rows.
Frame render(const raycast::Scene& scene, const Camera& camera, const Eigen::MatrixX3f& vertex_colour,
             const std::vector<SurfaceRing>& rings = {}, const RenderOptions& options = {});

/// Image position (x, y) [px] and depth [m] of a body-frame point; z < 0 when behind the camera.
Eigen::Vector3d project(const Frame& frame, const Eigen::Vector3d& p);

/// Draws a polyline (rows of points [m]) `width_px` wide in `colour`; parts hidden behind the
/// surface (by more than `depth_slack_m`) are blended into the image at `hidden_alpha` (0: skipped).
void draw_polyline(Frame& frame, const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& points, const Rgb& colour,
                   double width_px, double depth_slack_m, float hidden_alpha = 0.25f);

}  // namespace hopnav::viz
