// Renders, colour maps and images: a lit sphere, determinism, depth-tested overlays, PNG I/O.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "hopnav/core/error.hpp"
#include "hopnav/mesh/generate.hpp"
#include "hopnav/viz/colormap.hpp"
#include "hopnav/viz/render.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::raycast;
using namespace hopnav::viz;

namespace {

const Scene& unit_sphere() {
  static const Scene s(mesh::geodesic_sphere(24));
  return s;
}

Frame sphere_frame(const RenderOptions& o = {}) {
  RenderOptions options = o;
  if (o.width == RenderOptions{}.width) {
    options.width = 101;
    options.height = 101;
  }
  const Camera camera = orbit_camera(Eigen::Vector3d::Zero(), 1.0, 30.0, 20.0, 1.6);
  return render(unit_sphere(), camera, {}, {}, options);
}

float luminance(const Image& im, int x, int y) {
  const Rgb c = im.get(x, y);
  return 0.2126f * c(0) + 0.7152f * c(1) + 0.0722f * c(2);
}

}  // namespace

TEST(Render, SphereLitFromTheCameraIsBrightestAtTheCentre) {
  const Frame f = sphere_frame();
  int bx = -1, by = -1;
  float best = -1.0f;
  for (int y = 0; y < f.image.height; ++y) {
    for (int x = 0; x < f.image.width; ++x) {
      if (f.face[static_cast<std::size_t>(y * f.image.width + x)] < 0) continue;
      if (luminance(f.image, x, y) > best) {
        best = luminance(f.image, x, y);
        bx = x;
        by = y;
      }
    }
  }
  EXPECT_NEAR(bx, 50, 2);
  EXPECT_NEAR(by, 50, 2);
  // Background at the corners, surface at the centre, darker toward the limb.
  const Rgb white(1.0f, 1.0f, 1.0f);
  for (const auto& [x, y] : {std::pair{0, 0}, {100, 0}, {0, 100}, {100, 100}}) {
    EXPECT_TRUE(f.image.get(x, y).isApprox(white)) << x << "," << y;
    EXPECT_EQ(f.face[static_cast<std::size_t>(y * 101 + x)], -1);
  }
  EXPECT_GE(f.face[50 * 101 + 50], 0);
  EXPECT_LT(luminance(f.image, 50, 50 - 28), best);
  // Depth at the centre: eye distance minus the radius.
  const double eye = orbit_camera(Eigen::Vector3d::Zero(), 1.0, 30.0, 20.0, 1.6).eye.norm();
  EXPECT_NEAR(f.depth[50 * 101 + 50], eye - 1.0, 0.01);
}

TEST(Render, IsBitIdenticalAcrossRunsAndThreadCounts) {
  RenderOptions o;
  o.width = 160;
  o.height = 120;
  o.light_direction = Eigen::Vector3d(1.0, 0.3, 0.5);
  o.shadows = true;
  const Frame a = sphere_frame(o);
  const Frame b = sphere_frame(o);
  Frame c;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    c = sphere_frame(o);
  }
  EXPECT_EQ(a.image.rgb, b.image.rgb);
  EXPECT_EQ(a.image.rgb, c.image.rgb);
  EXPECT_EQ(encode_png(a.image), encode_png(c.image));
}

TEST(Render, VertexColoursAndRingsShowOnTheSurface) {
  const mesh::TriMesh& m = unit_sphere().mesh();
  Eigen::MatrixX3f colours(m.num_vertices(), 3);
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) colours.row(i) = Rgb(1.0f, 0.0f, 0.0f).transpose();
  const Camera camera = orbit_camera(Eigen::Vector3d::Zero(), 1.0, 0.0, 0.0, 1.6);
  RenderOptions o;
  o.width = o.height = 81;
  o.ambient = 1.0;  // unshaded: the colour itself
  const Frame red = render(unit_sphere(), camera, colours, {}, o);
  EXPECT_TRUE(red.image.get(40, 40).isApprox(Rgb(1.0f, 0.0f, 0.0f), 1e-2f));
  // A ring about the point facing the camera (+x) passes through the centre pixel's neighbourhood
  // only at its radius: the centre keeps its colour, a point at the ring's radius is green.
  SurfaceRing ring{Eigen::Vector3d::UnitX(), 0.3, 0.08, Rgb(0.0f, 1.0f, 0.0f), 0.0f};
  const Frame ringed = render(unit_sphere(), camera, colours, {ring}, o);
  EXPECT_TRUE(ringed.image.get(40, 40).isApprox(Rgb(1.0f, 0.0f, 0.0f), 1e-2f));
  const Eigen::Vector3d on_ring = Eigen::Vector3d(std::cos(0.3), std::sin(0.3), 0.0);  // chord ≈ 0.2995
  const Eigen::Vector3d p = project(ringed, on_ring);
  const Rgb c = ringed.image.get(static_cast<int>(p.x()), static_cast<int>(p.y()));
  EXPECT_GT(c(1), 0.5f);
  EXPECT_LT(c(0), 0.5f);
}

TEST(Render, PolylinesAreHiddenBehindTheBody) {
  const Camera camera = orbit_camera(Eigen::Vector3d::Zero(), 1.0, 0.0, 0.0, 1.6);
  RenderOptions o;
  o.width = o.height = 81;
  const Frame base = render(unit_sphere(), camera, {}, {}, o);
  // A segment in front of the sphere (x = 1.2) and one behind it (x = −1.2), both along y.
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> front(2, 3), back(2, 3);
  front << 1.2, -0.3, 0.0, 1.2, 0.3, 0.0;
  back << -1.2, -0.3, 0.0, -1.2, 0.3, 0.0;
  Frame f = base;
  draw_polyline(f, front, Rgb(0.0f, 0.0f, 1.0f), 2.0, 0.0, 0.0f);
  const Eigen::Vector3d c = project(f, Eigen::Vector3d(1.2, 0.0, 0.0));
  EXPECT_TRUE(f.image.get(static_cast<int>(c.x()), static_cast<int>(c.y())).isApprox(Rgb(0.0f, 0.0f, 1.0f)));
  Frame g = base;
  draw_polyline(g, back, Rgb(0.0f, 0.0f, 1.0f), 2.0, 0.0, 0.0f);
  EXPECT_EQ(g.image.rgb, base.image.rgb);
  // The image centre is where the camera looks.
  const Eigen::Vector3d centre = project(f, Eigen::Vector3d::Zero());
  EXPECT_NEAR(centre.x(), 40.5, 1e-9);
  EXPECT_NEAR(centre.y(), 40.5, 1e-9);
}

TEST(Render, RejectsBadSizesAndColourCounts) {
  const Camera camera = orbit_camera(Eigen::Vector3d::Zero(), 1.0, 0.0, 0.0);
  RenderOptions o;
  o.width = 0;
  EXPECT_THROW(render(unit_sphere(), camera, {}, {}, o), InputError);
  EXPECT_THROW(render(unit_sphere(), camera, Eigen::MatrixX3f::Zero(3, 3)), InputError);
  EXPECT_THROW(orbit_camera(Eigen::Vector3d::Zero(), -1.0, 0.0, 0.0), InputError);
  double az = 0.0, el = 0.0;
  EXPECT_TRUE(named_view("+z", az, el));
  EXPECT_EQ(el, 90.0);
  EXPECT_FALSE(named_view("top", az, el));
}

TEST(Colormap, ViridisMatchesMatplotlibsTable) {
  // matplotlib's viridis at 0, 0.25, 0.5, 0.75 and 1 (#440154, #3b528b, #21918c, #5ec962, #fde725).
  const std::pair<double, Rgb> known[] = {{0.0, {0.267f, 0.005f, 0.329f}},  {0.25, {0.231f, 0.322f, 0.545f}},
                                          {0.5, {0.129f, 0.569f, 0.549f}},  {0.75, {0.369f, 0.788f, 0.384f}},
                                          {1.0, {0.993f, 0.906f, 0.144f}}};
  for (const auto& [t, c] : known) EXPECT_LT((colour_at(Colormap::viridis, t) - c).cwiseAbs().maxCoeff(), 0.02f) << t;
  // Turbo's polynomial is rougher (Google's table: #30123b, #a4fc3c, #7a0403 at 0, 0.5, 1).
  const std::pair<double, Rgb> turbo[] = {{0.0, {0.190f, 0.072f, 0.232f}}, {0.5, {0.643f, 0.988f, 0.235f}}, {1.0, {0.480f, 0.016f, 0.011f}}};
  for (const auto& [t, c] : turbo) EXPECT_LT((colour_at(Colormap::turbo, t) - c).cwiseAbs().maxCoeff(), 0.13f) << t;
  // Clamped outside [0, 1], NaN to the low end.
  EXPECT_TRUE(colour_at(Colormap::viridis, -3.0).isApprox(colour_at(Colormap::viridis, 0.0)));
  EXPECT_TRUE(colour_at(Colormap::viridis, 7.0).isApprox(colour_at(Colormap::viridis, 1.0)));
  EXPECT_TRUE(parse_colormap("turbo").has_value());
  EXPECT_FALSE(parse_colormap("jet").has_value());
}

TEST(Image, PngRoundTripsAndTextIsDrawn) {
  test::TempDir dir;
  Image im(37, 21, Rgb(0.2f, 0.4f, 0.6f));
  im.set(3, 4, Rgb(1.0f, 0.0f, 0.0f));
  draw_text(im, 10, 5, "V=1", Rgb(0.0f, 0.0f, 0.0f), 1);
  draw_colour_bar(im, 30, 2, 3, 16, Colormap::viridis, {0.0, 1.0}, "");
  const auto path = dir / "a.png";
  write_png(im, path);
  const Image back = read_png(path);
  EXPECT_EQ(back.width, 37);
  EXPECT_EQ(back.height, 21);
  EXPECT_EQ(back.rgb, im.rgb);
  int dark = 0;
  for (int y = 5; y < 14; ++y) {
    for (int x = 10; x < 30; ++x) dark += im.get(x, y).maxCoeff() < 0.05f;
  }
  EXPECT_GT(dark, 10);
  EXPECT_GT(text_size("V=1", 2).x(), text_size("V=1", 1).x());
  // Every glyph drawn whole: eight 8s ink eight times the pixels of one.
  auto ink = [](const std::string& text) {
    Image t(200, 20);
    draw_text(t, 0, 0, text, Rgb(0.0f, 0.0f, 0.0f), 1);
    return std::count(t.rgb.begin(), t.rgb.end(), std::uint8_t{0});
  };
  EXPECT_GT(ink("8"), 3 * 10);
  EXPECT_EQ(ink("88888888"), 8 * ink("8"));
  EXPECT_THROW(read_png(dir / "missing.png"), InputError);
  EXPECT_THROW(read_png(dir.write("bad.png", "not a png")), InputError);
}
