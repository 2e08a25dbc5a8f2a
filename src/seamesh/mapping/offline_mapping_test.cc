#include "seamesh/mapping/offline_mapping.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace seamesh {
namespace {

Pose at_x(double x) {
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(x, 0, 0);
  return T;
}

// Given poses every 0.01 s along x; frames at 0.0, 0.2 and 0.4 s mapped, the
// one at 0.2 s corrected by 5 cm along y and 2 degrees about z.
class PoseInMapTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (int k = 0; k <= 50; ++k) given_traj.push_back({0.01 * k, at_x(0.01 * k)});
    correction.linear() = Eigen::AngleAxisd(2 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    correction.translation() = Eigen::Vector3d(0, 0.05, 0);
    result.trajectory = {{0.0, at_x(0.0)}, {0.2, correction * at_x(0.2)}, {0.4, at_x(0.4)}};
  }
  Trajectory given_traj;
  Pose correction = Pose::Identity();
  OfflineMapResult result;
};

TEST_F(PoseInMapTest, AMappedFrameIsWhereItWasMapped) {
  const PoseLookup given(given_traj);
  const auto T = pose_in_map(result, given, 0.2);
  ASSERT_TRUE(T.has_value());
  EXPECT_TRUE(T->isApprox(correction * at_x(0.2)));
}

TEST_F(PoseInMapTest, AFrameBetweenTakesTheNearestMappedFramesCorrection) {
  const PoseLookup given(given_traj);
  const auto T = pose_in_map(result, given, 0.25);  // nearest mapped: 0.2 s
  ASSERT_TRUE(T.has_value());
  EXPECT_TRUE(T->isApprox(correction * at_x(0.25), 1e-9));
  const auto U = pose_in_map(result, given, 0.35);  // nearest mapped: 0.4 s, uncorrected
  ASSERT_TRUE(U.has_value());
  EXPECT_TRUE(U->isApprox(at_x(0.35), 1e-9));
}

TEST_F(PoseInMapTest, WithoutAGivenPoseOrAMapThereIsNoneOrTheGivenOne) {
  const PoseLookup given(given_traj);
  EXPECT_FALSE(pose_in_map(result, given, 2.0).has_value());  // no given pose within 0.02 s
  const OfflineMapResult empty;
  const auto T = pose_in_map(empty, given, 0.3);
  ASSERT_TRUE(T.has_value());
  EXPECT_TRUE(T->isApprox(at_x(0.3)));
}

}  // namespace
}  // namespace seamesh
