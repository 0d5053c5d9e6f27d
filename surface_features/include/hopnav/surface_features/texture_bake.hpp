#pragma once
/// Baking per-vertex fields into texture images through the body's uv atlas (the
/// parametrization), for value maps that viewers show on the surface.
#include <Eigen/Core>

#include "hopnav/mesh/tri_mesh.hpp"
#include "hopnav/viz/colormap.hpp"

namespace hopnav::surface_features {

/// Texel values: row y, column x holds the field at the texel centre u = (x + ½)/W,
/// v = 1 − (y + ½)/H (image row 0 at v = 1, as OBJ and glTF viewers sample it).
using Texels = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Rasterizes every face in uv space and interpolates `vertex_field` (one value per vertex, any
/// unit) barycentrically; texels no face covers are NaN, except within `padding_px` of a covered
/// texel, which take the mean of their covered neighbours (so that filtering at seams does not
/// bleed background). Deterministic. Throws InputError for wrong sizes or a non-positive size.
Texels bake_field(const mesh::TriMesh& mesh, const Eigen::MatrixX2d& corner_uv, const Eigen::VectorXd& vertex_field, int width,
                  int height, int padding_px = 4);

/// Colour-maps the texels over `range`; NaN texels get `empty`.
viz::Image colour_texels(const Texels& texels, viz::Colormap map, const viz::ColourRange& range,
                             const viz::Rgb& empty = viz::Rgb(0.5f, 0.5f, 0.5f));

}  // namespace hopnav::surface_features
