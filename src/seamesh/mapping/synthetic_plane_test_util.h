#pragma once
// Test helper: exact RGB-D frames of textured planes, ray-cast through the
// full camera model (distortion included), so texture and geometry errors of
// the mapper can be measured against a known answer.
#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/pose.h"

namespace seamesh::testutil {

// Colour (B, G, R) of the world plane z = const at (x, y) metres: smooth
// enough for bilinear sampling to be exact to a few levels, with saddle
// points every 2.5 cm that Shi-Tomasi finds.
inline cv::Vec3b plane_texture(double x, double y) {
  const double k = 2.0 * M_PI / 0.05;
  const double g = 128.0 + 90.0 * std::sin(k * x) * std::sin(k * y);
  const double r = 128.0 + 100.0 * std::sin(2.0 * M_PI * x / 0.7);
  const double b = 128.0 + 100.0 * std::cos(2.0 * M_PI * y / 0.55);
  auto c = [](double v) { return static_cast<uint8_t>(std::clamp(v + 0.5, 0.0, 255.0)); };
  return {c(b), c(g), c(r)};
}

struct PlaneFrame {
  cv::Mat color, depth_m;
};

// Camera at T_world_cam looking at the world plane z = plane_z (normal -z).
// Pixels whose ray misses the plane (or hits behind) get NaN depth, black.
inline PlaneFrame render_plane(const PinholeCamera& cam, const Pose& T_world_cam, double plane_z) {
  PlaneFrame f;
  f.color = cv::Mat(cam.height(), cam.width(), CV_8UC3, cv::Scalar::all(0));
  f.depth_m = cv::Mat(cam.height(), cam.width(), CV_32F, cv::Scalar::all(std::nan("")));
  const Eigen::Matrix3d R = T_world_cam.rotation();
  const Eigen::Vector3d o = T_world_cam.translation();
  for (int v = 0; v < cam.height(); ++v)
    for (int u = 0; u < cam.width(); ++u) {
      const Eigen::Vector3d ray_cam = cam.unproject(Eigen::Vector2d(u, v), 1.0);  // z = 1
      const Eigen::Vector3d ray_w = R * ray_cam;
      if (std::abs(ray_w.z()) < 1e-9) continue;
      const double s = (plane_z - o.z()) / ray_w.z();  // the camera depth of the hit (ray_cam.z = 1)
      if (s <= 0) continue;
      const Eigen::Vector3d p = o + s * ray_w;
      f.color.at<cv::Vec3b>(v, u) = plane_texture(p.x(), p.y());
      f.depth_m.at<float>(v, u) = static_cast<float>(s);
    }
  return f;
}

inline PinholeCamera tum_fr1_camera() {
  return PinholeCamera(640, 480, 517.306408, 516.469215, 318.643040, 255.313989,
                       {0.262383, -0.953104, -0.005358, 0.002628, 1.163314});
}

inline Pose translation(double x, double y, double z) {
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

}  // namespace seamesh::testutil
