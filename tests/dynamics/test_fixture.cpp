// The suite's shared fixture: builds the q32 Itokawa cached field (and, with
// HOPNAV_TEST_Q32_FIELD set, writes it there for every other test process; itokawa_q32.hpp).
#include <gtest/gtest.h>

#include "itokawa_q32.hpp"

TEST(Fixture, ItokawaQ32CachedField) {
  // Built afresh: a file left by an interrupted run may hold another build's field.
  const char* shared = std::getenv("HOPNAV_TEST_Q32_FIELD");
  if (shared) std::filesystem::remove(shared);
  HOPNAV_ITOKAWA_OR_SKIP(q);
  EXPECT_GT(q->cached->stats().nodes, 0);
  if (!shared) return;  // run by hand: nothing to share
  // The file the other tests will load gives the field that was built, query for query.
  ASSERT_TRUE(std::filesystem::exists(shared));
  const hopnav::core::H5File f(shared, hopnav::core::H5File::Mode::read);
  const hopnav::dynamics::CachedField loaded = hopnav::dynamics::CachedField::load(f, *q->exact, "/field");
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(300.0, 0.0, 0.0), Eigen::Vector3d(-150.0, 80.0, 120.0), Eigen::Vector3d(0.0, 0.0, 2000.0)}) {
    double u0 = 0.0, u1 = 0.0;
    Eigen::Vector3d g0, g1;
    q->cached->potential_acceleration(x, u0, g0);
    loaded.potential_acceleration(x, u1, g1);
    EXPECT_EQ(u0, u1);
    EXPECT_EQ(g0, g1);
  }
}
