#include "seamesh/mapping/pose_interpolation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace seamesh {
namespace {

Pose pose(double yaw_deg, const Eigen::Vector3d& t) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

double angle_deg(const Pose& a, const Pose& b) {
  return rotation_angle_rad(a.rotation().transpose() * b.rotation()) * 180.0 / M_PI;
}

TEST(PoseInterpolation, InterpolatesAndExtrapolatesAtConstantVelocity) {
  const StampedPose a{10.0, pose(10, {0, 0, 0})}, b{10.1, pose(20, {1, 2, 3})};
  for (const double t : {-0.5, 0.0, 0.25, 1.0, 1.3}) {
    const Pose T = interpolate_pose(a, b, 10.0 + 0.1 * t);
    const Pose want = pose(10 + 10 * t, {t, 2 * t, 3 * t});
    EXPECT_LT(angle_deg(T, want), 1e-9) << t;
    EXPECT_LT((T.translation() - want.translation()).norm(), 1e-9) << t;
  }
  EXPECT_TRUE(interpolate_pose(a, a, 11.0).isApprox(a.T_world_cam));
}

TEST(PoseInterpolation, DepthTimePoseFallsBackToTheCurrentPose) {
  const StampedPose prev{1.0, pose(0, {0, 0, 0})}, cur{1.033, pose(3, {0.1, 0, 0})};
  // 6 ms after the colour image: 6/33 of the last frame's motion further on.
  const Pose T = depth_time_pose(prev, cur, 1.039);
  EXPECT_NEAR(angle_deg(T, cur.T_world_cam), 3.0 * 6 / 33, 1e-9);
  EXPECT_NEAR(T.translation().x(), 0.1 + 0.1 * 6 / 33, 1e-9);
  // A gap (lost tracking) or a previous pose that is not older: no velocity.
  EXPECT_TRUE(depth_time_pose({0.5, prev.T_world_cam}, cur, 1.039).isApprox(cur.T_world_cam));
  EXPECT_TRUE(depth_time_pose(cur, cur, 1.039).isApprox(cur.T_world_cam));
}

}  // namespace
}  // namespace seamesh
