#include "seamesh/eval/map_size.h"

#include <gtest/gtest.h>

#include <cmath>

namespace seamesh {
namespace {

TEST(MapSize, CountsPointsAndVoxelsOfAPlane) {
  // fx = 95: a pixel is 1.05 cm wide at 1 m, so no two pixels share a 1 cm voxel.
  const PinholeCamera cam(100, 80, 95, 95, 50, 40);
  cv::Mat depth(80, 100, CV_32FC1, cv::Scalar(1.0f));
  depth(cv::Rect(0, 0, 10, 80)).setTo(std::nanf(""));  // 800 invalid pixels
  MapSizeCounter c(0.01);
  c.add_keyframe(cam, depth, Pose::Identity());
  EXPECT_EQ(c.points(), 100u * 80u - 800u);
  EXPECT_EQ(c.voxels(), 90u * 80u);
  // The same view again adds points but no voxels.
  c.add_keyframe(cam, depth, Pose::Identity());
  EXPECT_EQ(c.points(), 2u * (100u * 80u - 800u));
  EXPECT_EQ(c.voxels(), 90u * 80u);
  EXPECT_EQ(c.keyframes(), 2u);
  // Half as far, a pixel is 0.53 cm, so neighbours share voxels: the count is
  // the number of 1 cm cells the plane's extent covers,
  // x in [-50, 49] / 95 * 0.5 m -> cells -27..25, y in [-40, 39] / 95 * 0.5 m -> -22..20.
  MapSizeCounter near(0.01);
  cv::Mat d2(80, 100, CV_32FC1, cv::Scalar(0.5f));
  near.add_keyframe(cam, d2, Pose::Identity());
  EXPECT_EQ(near.voxels(), 53u * 43u);
  // Moved by 1.5 voxels along x: the two views share all but the edge cells.
  Pose T = Pose::Identity();
  T.translation().x() = 0.015;
  near.add_keyframe(cam, d2, T);
  // x of the moved view: [-50, 49] / 95 * 0.5 m + 0.015 m -> cells -25..27; union with -27..25: -27..27.
  EXPECT_EQ(near.voxels(), 55u * 43u);
  EXPECT_GE(near.memory_bytes(), near.voxels() * 8);
}

// The count does not depend on the order the keyframes come in.
TEST(MapSize, VoxelCountIsOrderFree) {
  const PinholeCamera cam(100, 80, 95, 95, 50, 40);
  cv::Mat a(80, 100, CV_32FC1, cv::Scalar(0.7f)), b(80, 100, CV_32FC1, cv::Scalar(0.9f));
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  MapSizeCounter ab, ba;
  ab.add_keyframe(cam, a, Pose::Identity());
  ab.add_keyframe(cam, b, T);
  ba.add_keyframe(cam, b, T);
  ba.add_keyframe(cam, a, Pose::Identity());
  EXPECT_EQ(ab.voxels(), ba.voxels());
  EXPECT_GT(ab.voxels(), 0u);
}

// Past kExactVoxels the count is the sketch's estimate: within 1.5 % of the
// truth (about 4 standard errors), and the exact set's memory is released.
TEST(MapSize, LargeVoxelCountsAreEstimatedInBoundedMemory) {
  // fx = 95 at 1 m: every pixel is its own voxel; each keyframe moves 1 m
  // along x, so all voxels are new: 1600 x 900 = 1.44 M per keyframe.
  const PinholeCamera cam(1600, 900, 95, 95, 800, 450);
  const cv::Mat depth(900, 1600, CV_32FC1, cv::Scalar(1.0f));
  MapSizeCounter c(0.01);
  uint64_t truth = 0;
  for (int k = 0; k < 3; ++k) {
    Pose T = Pose::Identity();
    T.translation().x() = 20.0 * k;
    c.add_keyframe(cam, depth, T);
    truth += 1600u * 900u;
  }
  EXPECT_FALSE(c.voxels_exact());
  EXPECT_NEAR(static_cast<double>(c.voxels()), static_cast<double>(truth), 0.015 * truth);
  const uint64_t before = c.memory_bytes();
  // Seeing the same place again adds no voxels to the estimate either.
  c.add_keyframe(cam, depth, Pose::Identity());
  EXPECT_NEAR(static_cast<double>(c.voxels()), static_cast<double>(truth), 0.015 * truth);
  EXPECT_LE(c.memory_bytes(), before);
  EXPECT_LT(c.memory_bytes(), 64u << 20);  // one keyframe's scratch and the sketch, no voxel map
}

// Below kExactVoxels the count is exact, and the sketch agrees with it.
TEST(MapSize, SmallCountsStayExact) {
  const PinholeCamera cam(100, 80, 95, 95, 50, 40);
  const cv::Mat depth(80, 100, CV_32FC1, cv::Scalar(1.0f));
  MapSizeCounter c(0.01);
  c.add_keyframe(cam, depth, Pose::Identity());
  EXPECT_TRUE(c.voxels_exact());
  EXPECT_EQ(c.voxels(), 8000u);
}

}  // namespace
}  // namespace seamesh
