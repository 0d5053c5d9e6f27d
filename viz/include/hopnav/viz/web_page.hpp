#pragma once
/// The interactive value-map page: one self-contained HTML file (three.js inlined, vendored at
/// build time) showing a surface coloured by any of several per-vertex fields, with orbit
/// controls, a field selector and its colour bar, rings on the surface, optional polylines (hop
/// paths), and a facet's values on click. Opens from a file:// URL with no network.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "hopnav/core/matrix_types.hpp"
#include "hopnav/mesh/tri_mesh.hpp"
#include "hopnav/viz/colormap.hpp"
#include "hopnav/viz/render.hpp"

namespace hopnav::viz {

/// One selectable field: per-vertex values of the mesh in display units (NaN: no value, drawn
/// grey), its colour-bar label (with the unit) and range.
struct PageField {
  std::string key;    ///< the selector's entry ("value", "slope", ...)
  std::string label;  ///< e.g. "slope [deg]"
  Eigen::VectorXd values;
  ColourRange range;
  int decimals = 3;   ///< digits after the point in the colour bar and the click panel
};

struct PageOptions {
  std::string title = "hopnav";
  Colormap colormap = Colormap::viridis;
  /// Meshes with more faces are simplified to about this many for the page (mesh::simplify_mesh),
  /// each field carried to the new vertices from the nearest point of the original surface
  /// (barycentric): a browser's WebGL keeps 200,000 faces interactive on a laptop GPU and under
  /// SwiftShader; the page says when it shows a simplified surface. 0: never simplify.
  std::int64_t max_faces = 200000;
};

/// What went into a page.
struct PageStats {
  std::int64_t faces = 0, vertices = 0;  ///< of the mesh the page shows
  std::int64_t source_faces = 0;         ///< of the mesh given
  bool simplified = false;
  std::int64_t ring_segments = 0, path_points = 0;
  std::size_t bytes = 0;
};

/// The page's HTML. `mesh` [m, body frame]; every field has one value per vertex of `mesh`
/// (InputError otherwise); `rings` are drawn where the sphere of their radius about their
/// centre cuts the surface (in their colour); `paths` [m] as polylines.
std::string value_map_page(const mesh::TriMesh& mesh, const std::vector<PageField>& fields, const std::vector<SurfaceRing>& rings,
                           const std::vector<Points3>& paths, const PageOptions& options = {}, PageStats* stats = nullptr);

/// value_map_page written to `path` atomically.
PageStats write_value_map_page(const std::filesystem::path& path, const mesh::TriMesh& mesh, const std::vector<PageField>& fields,
                               const std::vector<SurfaceRing>& rings, const std::vector<Points3>& paths, const PageOptions& options = {});

/// Line segments (two rows each) where the sphere |x − centre| = radius_m cuts the triangles of
/// `mesh` (marching triangles on the distance to the centre) [m].
Points3 sphere_cut_segments(const mesh::TriMesh& mesh, const Eigen::Vector3d& centre, double radius_m);

}  // namespace hopnav::viz
