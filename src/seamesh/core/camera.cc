#include "seamesh/core/camera.h"

#include <fmt/format.h>

#include <Eigen/LU>

#include <cmath>
#include <mutex>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"

namespace seamesh {

struct PinholeCamera::Maps {
  std::once_flag once;
  cv::Mat map1, map2;
};

PinholeCamera::PinholeCamera(int width, int height, double fx, double fy, double cx, double cy,
                             std::array<double, 5> dist)
    : width_(width), height_(height), fx_(fx), fy_(fy), cx_(cx), cy_(cy), dist_(dist),
      maps_(std::make_shared<Maps>()) {
  if (width <= 0 || height <= 0)
    throw Error(fmt::format("camera: image size must be positive, got {}x{}", width, height));
  if (fx == 0.0 || fy == 0.0 || !std::isfinite(fx) || !std::isfinite(fy))
    throw Error(fmt::format("camera: focal lengths must be finite and non-zero, got fx={} fy={}", fx, fy));
}

bool PinholeCamera::has_distortion() const {
  for (double d : dist_)
    if (d != 0.0) return true;
  return false;
}

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d K;
  K << fx_, 0, cx_, 0, fy_, cy_, 0, 0, 1;
  return K;
}

Eigen::Vector2d PinholeCamera::distort_normalized(const Eigen::Vector2d& xn) const {
  const double x = xn.x(), y = xn.y();
  const double k1 = dist_[0], k2 = dist_[1], p1 = dist_[2], p2 = dist_[3], k3 = dist_[4];
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  const double yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
  return {xd, yd};
}

Eigen::Vector2d PinholeCamera::project(const Eigen::Vector3d& p_cam) const {
  const Eigen::Vector2d xd = distort_normalized({p_cam.x() / p_cam.z(), p_cam.y() / p_cam.z()});
  return {fx_ * xd.x() + cx_, fy_ * xd.y() + cy_};
}

Eigen::Vector2d PinholeCamera::undistort_point(const Eigen::Vector2d& px) const {
  if (!has_distortion()) return px;
  const Eigen::Vector2d xd((px.x() - cx_) / fx_, (px.y() - cy_) / fy_);
  // Gauss-Newton on distort(x) = xd with a numerical 2x2 Jacobian; starts
  // from the fixed-point guess x = xd. Converges in a few iterations.
  Eigen::Vector2d x = xd;
  for (int it = 0; it < 20; ++it) {
    const Eigen::Vector2d r = distort_normalized(x) - xd;
    if (r.squaredNorm() < 1e-24) break;
    const double h = 1e-7;
    Eigen::Matrix2d J;
    J.col(0) = (distort_normalized(x + Eigen::Vector2d(h, 0)) - distort_normalized(x)) / h;
    J.col(1) = (distort_normalized(x + Eigen::Vector2d(0, h)) - distort_normalized(x)) / h;
    const double det = J.determinant();
    if (std::abs(det) < 1e-12) break;
    x -= J.inverse() * r;
  }
  return {fx_ * x.x() + cx_, fy_ * x.y() + cy_};
}

cv::Mat PinholeCamera::undistort_image(const cv::Mat& image) const {
  if (image.empty()) throw Error("camera: undistort_image given an empty image");
  if (image.cols != width_ || image.rows != height_)
    throw Error(fmt::format("camera: image is {}x{} but the camera is {}x{}", image.cols,
                            image.rows, width_, height_));
  if (!has_distortion()) return image.clone();
  std::call_once(maps_->once, [this] {
    cv::Mat K = (cv::Mat_<double>(3, 3) << fx_, 0, cx_, 0, fy_, cy_, 0, 0, 1);
    cv::Mat D = (cv::Mat_<double>(1, 5) << dist_[0], dist_[1], dist_[2], dist_[3], dist_[4]);
    cv::initUndistortRectifyMap(K, D, cv::Mat(), K, cv::Size(width_, height_), CV_32FC1,
                                maps_->map1, maps_->map2);
  });
  const bool is_depth = image.depth() == CV_32F || image.depth() == CV_16U;
  cv::Mat out;
  cv::remap(image, out, maps_->map1, maps_->map2, is_depth ? cv::INTER_NEAREST : cv::INTER_LINEAR,
            cv::BORDER_CONSTANT,
            image.depth() == CV_32F ? cv::Scalar::all(std::nan("")) : cv::Scalar::all(0));
  return out;
}

std::string PinholeCamera::describe() const {
  return fmt::format("{}x{} fx={:.4f} fy={:.4f} cx={:.4f} cy={:.4f} k1={} k2={} p1={} p2={} k3={}",
                     width_, height_, fx_, fy_, cx_, cy_, dist_[0], dist_[1], dist_[2], dist_[3],
                     dist_[4]);
}

}  // namespace seamesh
