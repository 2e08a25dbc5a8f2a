#include "seamesh/core/pose.h"

#include <gtest/gtest.h>

#include <cmath>

namespace seamesh {
namespace {

Pose sample_pose() {
  return make_pose(Eigen::Vector3d(1.5, -0.25, 3.0),
                   Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -0.5).normalized())));
}

TEST(Pose, TumRoundTrip) {
  const Pose T = sample_pose();
  const Pose back = pose_from_tum(pose_to_tum(T));
  EXPECT_TRUE(back.isApprox(T, 1e-12));
}

TEST(Pose, TumOrderIsXyzw) {
  // 90 degrees about z: q = (0, 0, sin45, cos45) in x y z w.
  const Pose T = make_pose(Eigen::Vector3d(1, 2, 3), Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())));
  const auto v = pose_to_tum(T);
  EXPECT_DOUBLE_EQ(v[0], 1);
  EXPECT_DOUBLE_EQ(v[2], 3);
  EXPECT_NEAR(v[3], 0, 1e-12);
  EXPECT_NEAR(v[5], std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(v[6], std::sqrt(0.5), 1e-12);
}

TEST(Pose, KittiRoundTripAndRowMajor) {
  const Pose T = sample_pose();
  const auto k = pose_to_kitti(T);
  EXPECT_DOUBLE_EQ(k[3], 1.5);
  EXPECT_DOUBLE_EQ(k[7], -0.25);
  EXPECT_DOUBLE_EQ(k[11], 3.0);
  EXPECT_DOUBLE_EQ(k[1], T.linear()(0, 1));
  EXPECT_TRUE(pose_from_kitti(k).isApprox(T, 1e-12));
}

TEST(Pose, OrthonormalizeNeverReturnsAReflection) {
  Eigen::Matrix3d M = Eigen::Matrix3d::Identity();
  M(2, 2) = -1;  // a reflection
  const Eigen::Matrix3d R = orthonormalize(M);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
}

TEST(Pose, RotationExpAndLogAreInverse) {
  const Eigen::Vector3d w(0.3, -0.2, 0.5);
  const Eigen::Matrix3d R = rotation_exp(w);
  EXPECT_TRUE(R.isApprox(Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix(), 1e-12));
  EXPECT_TRUE(rotation_log(R).isApprox(w, 1e-12));
  EXPECT_NEAR(rotation_angle_rad(R), w.norm(), 1e-12);
  // A vanishing angle: the first-order form, still a rotation to rounding.
  const Eigen::Vector3d tiny(1e-14, -2e-14, 3e-14);
  const Eigen::Matrix3d Rt = rotation_exp(tiny);
  EXPECT_NEAR((Rt - Eigen::Matrix3d::Identity()).norm(), std::sqrt(2.0) * tiny.norm(), 1e-20);
  EXPECT_TRUE(rotation_exp(Eigen::Vector3d::Zero()).isIdentity(0.0));
  EXPECT_TRUE(rotation_log(Eigen::Matrix3d::Identity()).isZero(1e-15));
}

TEST(Pose, RotationAngle) {
  EXPECT_NEAR(rotation_angle_rad(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix()), 0.3, 1e-12);
  EXPECT_NEAR(rotation_angle_rad(Eigen::Matrix3d::Identity()), 0.0, 1e-12);
}

TEST(Pose, PowerRepeatsTheMotion) {
  Pose T = Pose::Identity();
  T.linear() = rotation_exp(Eigen::Vector3d(0.3, -0.2, 0.5));
  T.translation() = Eigen::Vector3d(0.1, 0.4, -0.3);
  const auto near = [](const Pose& a, const Pose& b) { return (a.matrix() - b.matrix()).norm() < 1e-9; };
  EXPECT_TRUE(near(pose_power(T, 1.0), T));
  EXPECT_TRUE(near(pose_power(T, 2.0), T * T));
  EXPECT_TRUE(near(pose_power(T, 3.0), T * T * T));
  EXPECT_TRUE(near(pose_power(T, 0.0), Pose::Identity()));
  EXPECT_TRUE(near(pose_power(T, -1.0), T.inverse()));
  const Pose h = pose_power(T, 0.5);
  EXPECT_TRUE(near(h * h, T));
  // A pure translation scales linearly; a tiny rotation stays well defined.
  Pose t = Pose::Identity();
  t.translation() = Eigen::Vector3d(1, 2, 3);
  EXPECT_TRUE((pose_power(t, 2.5).translation() - 2.5 * t.translation()).norm() < 1e-12);
  Pose e = t;
  e.linear() = rotation_exp(Eigen::Vector3d(1e-10, 0, 0));
  EXPECT_TRUE(near(pose_power(e, 2.0), e * e));
}

TEST(Pose, RotationQuaternionAllowsRoundingOnlyAndNeverOverflows) {
  EXPECT_TRUE(is_rotation_quaternion(1, 0, 0, 0));
  EXPECT_TRUE(is_rotation_quaternion(0.7071, 0.7071, 0, 0));  // four digits, as text carries them
  EXPECT_TRUE(is_rotation_quaternion(1.05, 0, 0, 0));
  EXPECT_FALSE(is_rotation_quaternion(1.2, 0, 0, 0));
  EXPECT_FALSE(is_rotation_quaternion(0, 0, 0, 0));
  // Squares of these overflow; a plain norm is inf, and a plain normalise the identity.
  EXPECT_FALSE(is_rotation_quaternion(1e200, 1e200, 0, 0));
  EXPECT_NEAR(quaternion_norm(3e200, 4e200, 0, 0), 5e200, 1e186);
  EXPECT_FALSE(is_rotation_quaternion(std::nan(""), 0, 0, 0));
}

}  // namespace
}  // namespace seamesh
