#include "seamesh/core/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>

#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/core/settings.h"

namespace seamesh {
namespace {

PinholeCamera tum_fr1() {
  return PinholeCamera(640, 480, 517.306408, 516.469215, 318.643040, 255.313989,
                       {0.262383, -0.953104, -0.005358, 0.002628, 1.163314});
}

// set_camera writes keys that read_camera gives back, digit for digit.
TEST(CameraSettings, SetCameraReadsBack) {
  const PinholeCamera cam(752, 480, 435.2046959714599, 435.2046959714599, 367.4517211914062, 252.2008514404297,
                          {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05, 0.0});
  Settings s;
  EXPECT_FALSE(has_camera(s));
  set_camera(&s, cam);
  ASSERT_TRUE(has_camera(s));
  const PinholeCamera back = read_camera(s);
  EXPECT_EQ(back.width(), 752);
  EXPECT_EQ(back.height(), 480);
  EXPECT_NEAR(back.fx(), cam.fx(), 1e-6);
  EXPECT_NEAR(back.cy(), cam.cy(), 1e-6);
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(back.distortion()[k], cam.distortion()[k], 1e-12) << k;
}

TEST(Camera, ProjectThenUnprojectReturnsThePoint) {
  const PinholeCamera cam = tum_fr1();
  for (double x : {-0.5, 0.0, 0.3})
    for (double y : {-0.4, 0.1, 0.35})
      for (double z : {0.5, 1.7, 4.0}) {
        const Eigen::Vector3d p(x * z, y * z, z);
        const Eigen::Vector2d px = cam.project(p);
        const Eigen::Vector3d back = cam.unproject(px, z);
        EXPECT_NEAR((back - p).norm(), 0.0, 1e-6) << x << " " << y << " " << z;
      }
}

TEST(Camera, UndistortPointInvertsDistortion) {
  const PinholeCamera cam = tum_fr1();
  for (double u = 0; u <= 640; u += 80)
    for (double v = 0; v <= 480; v += 80) {
      const Eigen::Vector2d und(u, v);
      const Eigen::Vector3d ray = cam.unproject_undistorted(und, 1.0);
      const Eigen::Vector2d dist = cam.project(ray);
      EXPECT_NEAR((cam.undistort_point(dist) - und).norm(), 0.0, 1e-6);
    }
}

TEST(Camera, NoDistortionIsIdentity) {
  const PinholeCamera cam(100, 80, 50, 50, 50, 40);
  EXPECT_FALSE(cam.has_distortion());
  const Eigen::Vector2d px(12.5, 33.25);
  EXPECT_EQ(cam.undistort_point(px), px);
  const Eigen::Vector3d p(0.2, -0.1, 2.0);
  EXPECT_NEAR((cam.project(p) - cam.project_undistorted(p)).norm(), 0.0, 1e-12);
}

TEST(Camera, UndistortImageMatchesPointModel) {
  const PinholeCamera cam = tum_fr1();
  // A single bright pixel in the raw image must land at its undistorted location.
  cv::Mat raw(480, 640, CV_32FC1, cv::Scalar(0));
  const Eigen::Vector2d px_dist(100, 80);
  raw.at<float>(80, 100) = 1.0f;
  const cv::Mat und = cam.undistort_image(raw);
  const Eigen::Vector2d expect = cam.undistort_point(px_dist);
  cv::Point max_loc;
  cv::minMaxLoc(und, nullptr, nullptr, nullptr, &max_loc);
  EXPECT_NEAR(max_loc.x, expect.x(), 1.5);
  EXPECT_NEAR(max_loc.y, expect.y(), 1.5);
  // Cached maps are reused: a second call gives the same result.
  EXPECT_EQ(cv::norm(cam.undistort_image(raw), und, cv::NORM_INF), 0.0);
}

TEST(Camera, RejectsBadIntrinsicsAndSizes) {
  EXPECT_THROW(PinholeCamera(0, 480, 500, 500, 320, 240), Error);
  EXPECT_THROW(PinholeCamera(640, 480, 0, 500, 320, 240), Error);
  const PinholeCamera cam(640, 480, 500, 500, 320, 240, {0.1, 0, 0, 0, 0});
  EXPECT_THROW(cam.undistort_image(cv::Mat(10, 10, CV_8UC3)), Error);
  EXPECT_THROW(cam.undistort_image(cv::Mat()), Error);
}

}  // namespace
}  // namespace seamesh
