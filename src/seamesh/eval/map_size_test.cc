#include "seamesh/eval/map_size.h"

#include <gtest/gtest.h>

#include <cmath>

namespace seamesh {
namespace {

TEST(MapSize, CountsPointsAndVoxelsOfAPlane) {
  const PinholeCamera cam(100, 80, 100, 100, 50, 40);
  cv::Mat depth(80, 100, CV_32FC1, cv::Scalar(1.0f));
  depth(cv::Rect(0, 0, 10, 80)).setTo(std::nanf(""));  // 800 invalid pixels
  MapSizeCounter c(0.01);
  c.add_keyframe(cam, depth, Pose::Identity());
  EXPECT_EQ(c.points(), 100u * 80u - 800u);
  // The plane z = 1 spans 0.9 m x 0.8 m: about 90 x 80 voxels of 1 cm, each
  // pixel being 1 cm wide at this depth.
  EXPECT_NEAR((double)c.voxels(), 90.0 * 80.0, 90.0 * 80.0 * 0.05);
  // The same view again adds points but no voxels.
  c.add_keyframe(cam, depth, Pose::Identity());
  EXPECT_EQ(c.points(), 2u * (100u * 80u - 800u));
  EXPECT_NEAR((double)c.voxels(), 90.0 * 80.0, 90.0 * 80.0 * 0.05);
  EXPECT_EQ(c.keyframes(), 2u);
}

}  // namespace
}  // namespace seamesh
