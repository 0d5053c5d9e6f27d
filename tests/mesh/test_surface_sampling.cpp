#include <gtest/gtest.h>

#include "hopnav/mesh/surface_sampling.hpp"

using namespace hopnav::mesh;

TEST(SurfaceSampling, PointsLieOnTheirFacesAndSpreadByArea) {
  // Two unit squares side by side in z = 0, the right one 3x as long: it should get 3/4 of the points.
  TriMesh m;
  m.vertices.resize(6, 3);
  m.vertices << 0, 0, 0, 1, 0, 0, 4, 0, 0, 0, 1, 0, 1, 1, 0, 4, 1, 0;
  m.faces.resize(4, 3);
  m.faces << 0, 1, 4, 0, 4, 3, 1, 2, 5, 1, 5, 4;
  const SurfaceSamples s = sample_surface(m, 40000, 3);
  ASSERT_EQ(s.points.rows(), 40000);
  int right = 0;
  for (Eigen::Index i = 0; i < s.points.rows(); ++i) {
    EXPECT_EQ(s.points(i, 2), 0.0);
    const bool in_right = s.points(i, 0) >= 1.0;
    EXPECT_EQ(in_right, s.faces(i) >= 2) << i;
    right += in_right;
  }
  EXPECT_NEAR(right / 40000.0, 0.75, 0.01);  // binomial sigma 0.002
  const SurfaceSamples again = sample_surface(m, 40000, 3);
  EXPECT_TRUE((again.points.array() == s.points.array()).all());
  EXPECT_FALSE((sample_surface(m, 40000, 4).points.array() == s.points.array()).all());
}
