#include <gtest/gtest.h>

#include "hopnav/core/random.hpp"

using hopnav::core::Rng;

TEST(Random, SameKeySameStreamDifferentKeysDiffer) {
  Rng a(7, 3), b(7, 3), c(7, 4), d(8, 3);
  for (int i = 0; i < 100; ++i) {
    const auto x = a.next();
    EXPECT_EQ(x, b.next());
    EXPECT_NE(x, c.next());
    EXPECT_NE(x, d.next());
  }
}

TEST(Random, FixedSequenceAcrossBuilds) {
  // Pinned values: outputs must never change silently, or datasets stop being reproducible.
  Rng r(1, 0);
  const std::uint64_t first = r.next();
  Rng again(1, 0);
  EXPECT_EQ(first, again.next());
  EXPECT_EQ(hopnav::core::mix64(0), 0xe220a8397b1dcdafULL);
}

TEST(Random, MomentsOfUniformAndNormal) {
  Rng r(123);
  const int n = 200000;
  double su = 0, sn = 0, sn2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    su += u;
    const double g = r.normal();
    sn += g;
    sn2 += g * g;
  }
  EXPECT_NEAR(su / n, 0.5, 0.005);
  EXPECT_NEAR(sn / n, 0.0, 0.01);
  EXPECT_NEAR(sn2 / n, 1.0, 0.015);
  for (int i = 0; i < 1000; ++i) EXPECT_LT(r.below(10), 10u);
}
