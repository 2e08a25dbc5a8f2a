#pragma once
// Pinhole camera with OpenCV's radial-tangential distortion (k1 k2 p1 p2 k3).
//
// Pixel conventions: (u, v) with u to the right and v down, the centre of the
// top-left pixel at (0, 0), as OpenCV. Camera frame: x right, y down, z forward
// (optical axis), metres.
//
// "Distorted" pixels are where a point appears in the raw image; "undistorted"
// pixels are where it would appear through an ideal pinhole with the same
// fx fy cx cy. Depth images are registered to the raw (distorted) colour image,
// so a keypoint's depth is read at its distorted pixel and it is back-projected
// from its undistorted pixel.
#include <Eigen/Core>
#include <array>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

namespace seamesh {

class PinholeCamera {
 public:
  PinholeCamera() = default;
  // dist = {k1, k2, p1, p2, k3}. Throws seamesh::Error when the intrinsics are
  // not usable (size <= 0, fx or fy == 0).
  PinholeCamera(int width, int height, double fx, double fy, double cx, double cy,
                std::array<double, 5> dist = {0, 0, 0, 0, 0});

  int width() const { return width_; }
  int height() const { return height_; }
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  const std::array<double, 5>& distortion() const { return dist_; }
  bool has_distortion() const;
  Eigen::Matrix3d K() const;

  // Ideal pinhole projection of a point in the camera frame (no distortion).
  // The caller ensures p_cam.z() > 0.
  Eigen::Vector2d project_undistorted(const Eigen::Vector3d& p_cam) const {
    return {fx_ * p_cam.x() / p_cam.z() + cx_, fy_ * p_cam.y() / p_cam.z() + cy_};
  }
  // Projection into the raw image, distortion applied.
  Eigen::Vector2d project(const Eigen::Vector3d& p_cam) const;

  // Back-projection of an undistorted pixel at depth z (metres along the
  // optical axis, not range): returns the point in the camera frame.
  Eigen::Vector3d unproject_undistorted(const Eigen::Vector2d& px_undist, double depth_m) const {
    return {(px_undist.x() - cx_) / fx_ * depth_m, (px_undist.y() - cy_) / fy_ * depth_m, depth_m};
  }
  // Back-projection of a raw (distorted) pixel at depth z.
  Eigen::Vector3d unproject(const Eigen::Vector2d& px_dist, double depth_m) const {
    return unproject_undistorted(undistort_point(px_dist), depth_m);
  }

  // Normalised coordinates <-> pixels, distortion applied on the normalised plane.
  Eigen::Vector2d distort_normalized(const Eigen::Vector2d& xn) const;
  // Raw pixel -> undistorted pixel (iterative inversion, converges to <1e-6 px
  // inside the image for the distortions of real cameras).
  Eigen::Vector2d undistort_point(const Eigen::Vector2d& px_dist) const;

  // Undistorts a whole image with maps computed once and cached (thread-safe).
  // Interpolation: bilinear for colour, nearest for depth (CV_32F / CV_16U),
  // so depth edges are not blended.
  cv::Mat undistort_image(const cv::Mat& image) const;

  // Human-readable one-liner for logs.
  std::string describe() const;

 private:
  struct Maps;
  int width_ = 0, height_ = 0;
  double fx_ = 0, fy_ = 0, cx_ = 0, cy_ = 0;
  std::array<double, 5> dist_{0, 0, 0, 0, 0};
  std::shared_ptr<Maps> maps_;  // lazily built undistortion maps
};

}  // namespace seamesh
