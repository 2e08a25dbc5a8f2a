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
}

}  // namespace
}  // namespace seamesh
