#include "seamesh/core/rolling_shutter.h"

#include <gtest/gtest.h>

#include <cmath>

#include "seamesh/core/camera.h"

namespace seamesh {
namespace {

RollingShutter moving(double line_s) {
  RollingShutter rs;
  rs.line_s = line_s;
  rs.mid_row = 240;
  rs.omega_cam_rad_s = Eigen::Vector3d(0.3, -1.1, 0.4);  // ~70 deg/s, as TUM fr1/rpy at its fastest
  rs.v_cam_m_s = Eigen::Vector3d(0.2, -0.1, 0.3);
  return rs;
}

// The pose of the camera at time tau after the pose, constant body velocity,
// integrated in small steps (independent of T_cam_camrow's closed form).
Pose integrated(const Pose& T_world_cam, const RollingShutter& rs, double tau) {
  Pose T = T_world_cam;
  const int n = 1000;
  const double h = tau / n;
  const Eigen::Vector3d w = rs.omega_cam_rad_s;
  for (int i = 0; i < n; ++i) {
    Pose step = Pose::Identity();
    step.linear() = Eigen::AngleAxisd(w.norm() * h, w.normalized()).toRotationMatrix();
    T.translation() += T.linear() * rs.v_cam_m_s * h;
    T.linear() = T.linear() * step.linear();
  }
  return T;
}

TEST(RollingShutter, RowPoseIsTheConstantVelocityPoseAtTheRowTime) {
  const RollingShutter rs = moving(3e-5);
  EXPECT_TRUE(rs.T_cam_camrow(rs.mid_row).isApprox(Pose::Identity()));
  for (double row : {0.0, 100.0, 479.0}) {
    const double tau = rs.row_time_s(row);
    EXPECT_DOUBLE_EQ(tau, (row - 240) * 3e-5);
    const Pose T_world_cam = Pose::Identity();
    const Pose a = T_world_cam * rs.T_cam_camrow(row);
    const Pose b = integrated(T_world_cam, rs, tau);
    EXPECT_LT((a.linear() - b.linear()).norm(), 1e-9) << row;
    // Translation: v is in the frame at the pose time, the integral uses the
    // rotating frame: they differ by O(|w| tau^2 |v|) ~ 1e-6 m here.
    EXPECT_LT((a.translation() - b.translation()).norm(), 1e-5) << row;
  }
  RollingShutter clamped = rs;
  clamped.height = 480;
  EXPECT_DOUBLE_EQ(clamped.row_time_s(-1e6), clamped.row_time_s(0));
  EXPECT_DOUBLE_EQ(clamped.row_time_s(1e9), clamped.row_time_s(479));
  EXPECT_DOUBLE_EQ(clamped.row_time_s(300), rs.row_time_s(300));
  RollingShutter still;
  still.line_s = 3e-5;
  EXPECT_FALSE(still.active());
  EXPECT_FALSE(RollingShutter{}.active());
  EXPECT_TRUE(rs.active());
}

TEST(RollingShutter, ToRowCameraFindsTheSelfConsistentRow) {
  const PinholeCamera cam(640, 480, 517.3, 516.5, 318.6, 255.3, {0.26, -0.95, -0.005, 0.003, 1.16});
  const RollingShutter rs = moving(3e-5);
  const auto row_of = [&cam](const Eigen::Vector3d& p) { return cam.project(p).y(); };
  int tested = 0;
  for (double x = -0.5; x <= 0.5; x += 0.25)
    for (double y = -0.4; y <= 0.4; y += 0.2) {
      const Eigen::Vector3d p_cam(x, y, 1.5);
      double row = 0;
      const Eigen::Vector3d p_row = to_row_camera(rs, p_cam, row_of, &row);
      // Self-consistent: the camera at that row's time sees the point on that row.
      EXPECT_NEAR(row_of(p_row), row, 1e-3);
      EXPECT_TRUE((rs.T_cam_camrow(row) * p_row).isApprox(p_cam, 1e-9));
      // And it is a real shift: 70 deg/s over up to 7 ms is several pixels.
      const double shift = (cam.project(p_row) - cam.project(p_cam)).norm();
      if (std::abs(row - 240) > 150) {
        EXPECT_GT(shift, 2.0);
      }
      ++tested;
    }
  EXPECT_EQ(tested, 25);
  // Global shutter: unchanged.
  double row = 0;
  const Eigen::Vector3d p(0.1, 0.2, 2.0);
  EXPECT_EQ(to_row_camera(RollingShutter{}, p, row_of, &row), p);
  EXPECT_NEAR(row, row_of(p), 1e-12);
}

TEST(RollingShutter, CameraVelocityRecoversAKnownMotion) {
  const RollingShutter rs = moving(3e-5);
  Pose T_world_a = Pose::Identity();
  T_world_a.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T_world_a.translation() = Eigen::Vector3d(1, -2, 0.5);
  const double dt = 0.02;
  const Pose T_world_b = integrated(T_world_a, rs, dt);
  Eigen::Vector3d w, v;
  camera_velocity(T_world_a, 10.0, T_world_b, 10.0 + dt, &w, &v);
  EXPECT_LT((w - rs.omega_cam_rad_s).norm(), 1e-9);
  EXPECT_LT((v - rs.v_cam_m_s).norm(), 0.01 * rs.v_cam_m_s.norm());
  // A gap, or stamps out of order: no motion.
  camera_velocity(T_world_a, 10.0, T_world_b, 10.5, &w, &v);
  EXPECT_EQ(w.norm() + v.norm(), 0.0);
  camera_velocity(T_world_a, 10.0, T_world_b, 9.9, &w, &v);
  EXPECT_EQ(w.norm() + v.norm(), 0.0);
}

}  // namespace
}  // namespace seamesh
