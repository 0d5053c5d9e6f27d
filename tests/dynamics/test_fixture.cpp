// The suite's shared fixture: builds the q32 Itokawa cached field (and, with
// HOPNAV_TEST_Q32_FIELD set, writes it there for every other test process; itokawa_q32.hpp).
#include <gtest/gtest.h>

#include "itokawa_q32.hpp"

TEST(Fixture, ItokawaQ32CachedField) {
  // Built afresh: a file left by an interrupted run may hold another build's field.
  if (const char* shared = std::getenv("HOPNAV_TEST_Q32_FIELD")) std::filesystem::remove(shared);
  HOPNAV_ITOKAWA_OR_SKIP(q);
  EXPECT_GT(q->cached->stats().nodes, 0);
}
