#include "seamesh/pipeline/progress.h"

#include <gtest/gtest.h>

#include <limits>

namespace seamesh {
namespace {

TEST(Progress, EtaFormats) {
  EXPECT_EQ(format_eta(0), "0:00");
  EXPECT_EQ(format_eta(59.4), "0:59");
  EXPECT_EQ(format_eta(61), "1:01");
  EXPECT_EQ(format_eta(3600 + 62), "1:01:02");
  EXPECT_EQ(format_eta(-1), "?");
  EXPECT_EQ(format_eta(std::numeric_limits<double>::infinity()), "?");
}

TEST(Progress, LineHasRateAndRemainingTime) {
  // 10 of 40 in 5 s: 2 per second, 30 left, 15 s.
  EXPECT_EQ(format_progress("eval image", 10, 40, 5.0, "images", ""), "eval image 10/40  2.0 images/s  ETA 0:15");
  EXPECT_EQ(format_progress("map", 40, 40, 5.0, "frames", "mesh 5 vertices"),
            "map 40/40  8.0 frames/s  ETA 0:00  mesh 5 vertices");
}

TEST(Progress, UnknownTotalOrRateHasNoFiniteEta) {
  EXPECT_EQ(format_progress("run", 7, 0, 1.0, "frames", ""), "run 7  7.0 frames/s");
  EXPECT_EQ(format_progress("run", 0, 9, 0.0, "frames", ""), "run 0/9  0.0 frames/s  ETA ?");
}

}  // namespace
}  // namespace seamesh
