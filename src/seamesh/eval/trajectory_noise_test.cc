#include "seamesh/eval/trajectory_noise.h"

#include <gtest/gtest.h>

#include <cmath>

namespace seamesh {
namespace {

Trajectory still(size_t n, double dt) {
  Trajectory t(n);
  for (size_t k = 0; k < n; ++k) t[k].stamp_s = k * dt;
  return t;
}

TEST(TrajectoryNoise, DriftGrowsAsTheSquareRootOfTime) {
  // Over many seeds the mean squared position error after T seconds is
  // 3 (sigma^2 T) for three axes.
  const double mm = 20, T = 4.0, dt = 0.01;
  double sum1 = 0, sum4 = 0;
  const int seeds = 400;
  for (int s = 0; s < seeds; ++s) {
    const Trajectory d = with_random_walk_drift(still(401, dt), mm, 0.0, static_cast<uint32_t>(s));
    sum1 += d[100].T_world_cam.translation().squaredNorm();
    sum4 += d[400].T_world_cam.translation().squaredNorm();
  }
  const double var1 = sum1 / seeds, var4 = sum4 / seeds, expect4 = 3 * std::pow(mm * 1e-3, 2) * T;
  EXPECT_NEAR(var4, expect4, 0.2 * expect4);
  EXPECT_NEAR(var4 / var1, 4.0, 1.0);
}

TEST(TrajectoryNoise, IsDeterministicForASeedAndKeepsTheStamps) {
  const Trajectory a = with_random_walk_drift(still(50, 0.03), 10, 0.5, 3);
  const Trajectory b = with_random_walk_drift(still(50, 0.03), 10, 0.5, 3);
  const Trajectory c = with_random_walk_drift(still(50, 0.03), 10, 0.5, 4);
  ASSERT_EQ(a.size(), 50u);
  EXPECT_TRUE(a.back().T_world_cam.isApprox(b.back().T_world_cam));
  EXPECT_FALSE(a.back().T_world_cam.isApprox(c.back().T_world_cam));
  EXPECT_DOUBLE_EQ(a[10].stamp_s, 0.3);
  EXPECT_TRUE(a.front().T_world_cam.isApprox(Pose::Identity()));  // no time has passed at the first pose
}

}  // namespace
}  // namespace seamesh
