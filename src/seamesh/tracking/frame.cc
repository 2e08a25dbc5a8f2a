#include "seamesh/tracking/frame.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"
#include "seamesh/core/rolling_shutter.h"
#include "seamesh/tracking/place_recognition.h"

namespace seamesh::tracking {

void FeatureGrid::build(const Features& f, double min_x, double max_x, double min_y, double max_y) {
  min_x_ = min_x;
  max_x_ = max_x;
  min_y_ = min_y;
  max_y_ = max_y;
  inv_w_ = kCols / (max_x - min_x);
  inv_h_ = kRows / (max_y - min_y);
  // Two passes: count per cell, then place each feature at its cell's next
  // slot, so every cell lists its features in index order.
  std::vector<int> cell_of(f.size(), -1);
  start_.assign(kCols * kRows + 1, 0);
  for (size_t i = 0; i < f.size(); ++i) {
    const int cx = static_cast<int>(std::floor((f.px[i].x() - min_x_) * inv_w_));
    const int cy = static_cast<int>(std::floor((f.px[i].y() - min_y_) * inv_h_));
    if (cx < 0 || cy < 0 || cx >= kCols || cy >= kRows) continue;
    cell_of[i] = cy * kCols + cx;
    ++start_[cell_of[i] + 1];
  }
  for (int c = 0; c < kCols * kRows; ++c) start_[c + 1] += start_[c];
  entries_.resize(start_.back());
  std::vector<int> next(start_.begin(), start_.end() - 1);
  for (size_t i = 0; i < f.size(); ++i)
    if (cell_of[i] >= 0) entries_[next[cell_of[i]]++] = {f.px[i].x(), f.px[i].y(), static_cast<int>(i), f.octave[i]};
}

void FeatureGrid::in_area(double u, double v, double r, int min_level, int max_level, std::vector<int>& out) const {
  out.clear();
  const int x0 = std::max(0, static_cast<int>(std::floor((u - r - min_x_) * inv_w_)));
  const int x1 = std::min(kCols - 1, static_cast<int>(std::floor((u + r - min_x_) * inv_w_)));
  const int y0 = std::max(0, static_cast<int>(std::floor((v - r - min_y_) * inv_h_)));
  const int y1 = std::min(kRows - 1, static_cast<int>(std::floor((v + r - min_y_) * inv_h_)));
  if (x0 > x1 || y0 > y1 || start_.empty()) return;
  const int lo = min_level >= 0 ? min_level : std::numeric_limits<int>::min();
  const int hi = max_level >= 0 ? max_level : std::numeric_limits<int>::max();
  for (int y = y0; y <= y1; ++y) {
    // The cells x0..x1 of a row are consecutive: one run of entries.
    const Entry* e = entries_.data() + start_[y * kCols + x0];
    const Entry* end = entries_.data() + start_[y * kCols + x1 + 1];
    for (; e != end; ++e)
      if (e->octave >= lo && e->octave <= hi && std::abs(e->x - u) <= r && std::abs(e->y - v) <= r)
        out.push_back(e->index);
  }
}

FrameCamera FrameCamera::make(const PinholeCamera& cam, double bf, double th_depth_m, const ScalePyramid& pyr) {
  FrameCamera fc;
  fc.camera = cam;
  fc.bf = bf;
  fc.th_depth_m = th_depth_m;
  fc.pyramid = pyr;
  // Bounds of the undistorted image: undistort the border.
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  const int W = cam.width(), H = cam.height();
  for (int k = 0; k <= 20; ++k) {
    const double a = k / 20.0;
    for (const Eigen::Vector2d& p : {Eigen::Vector2d(a * (W - 1), 0), Eigen::Vector2d(a * (W - 1), H - 1),
                                     Eigen::Vector2d(0, a * (H - 1)), Eigen::Vector2d(W - 1, a * (H - 1))}) {
      const Eigen::Vector2d u = cam.has_distortion() ? cam.undistort_point(p) : p;
      x0 = std::min(x0, u.x());
      x1 = std::max(x1, u.x());
      y0 = std::min(y0, u.y());
      y1 = std::max(y1, u.y());
    }
  }
  fc.min_x = x0;
  fc.max_x = x1 + 1;
  fc.min_y = y0;
  fc.max_y = y1 + 1;
  return fc;
}

Eigen::Vector3d Frame::unproject_world(int i) const {
  const Eigen::Vector3d p_cam = cam->camera.unproject_undistorted(features.px[i], features.depth_m[i]);
  return T_cam_world.inverse() * p_cam;
}

bool FrameCamera::project(const Pose& T_cam_world, const Eigen::Vector3d& p_world, Eigen::Vector2d& px,
                          double& u_right, double& depth) const {
  const Eigen::Vector3d p = T_cam_world * p_world;
  if (p.z() <= 1e-6) return false;
  px = camera.project_undistorted(p);
  if (px.x() < min_x || px.x() >= max_x || px.y() < min_y || px.y() >= max_y) return false;
  u_right = px.x() - bf / p.z();
  depth = p.z();
  return true;
}

bool Frame::project(const Eigen::Vector3d& p_world, Eigen::Vector2d& px, double& u_right, double& depth) const {
  return cam->project(T_cam_world, p_world, px, u_right, depth);
}

namespace {
constexpr float kMinDepthM = 0.05f;  // nearer readings are invalid
}  // namespace

bool on_depth_edge(const cv::Mat& depth_m, int u, int v, float d, int radius_px) {
  const float lo = (1.f - kDepthEdgeStep) * d, hi = d / (1.f - kDepthEdgeStep);
  for (int y = std::max(0, v - radius_px); y <= std::min(depth_m.rows - 1, v + radius_px); ++y) {
    const float* r = depth_m.ptr<float>(y);
    for (int x = std::max(0, u - radius_px); x <= std::min(depth_m.cols - 1, u + radius_px); ++x)
      if (std::isfinite(r[x]) && r[x] > kMinDepthM && (r[x] < lo || r[x] > hi)) return true;
  }
  return false;
}

double lookup_depth(const PinholeCamera& camera, const cv::Mat& depth_m, const Eigen::Vector2d& px_raw,
                    const Eigen::Vector2d& px_undist, const Pose* T_depth_color, int edge_px) {
  Eigen::Vector2d q = px_raw;
  Eigen::Vector3d ray_d = Eigen::Vector3d::Zero();
  if (T_depth_color) {
    ray_d = T_depth_color->linear() * camera.unproject_undistorted(px_undist, 1.0);
    if (ray_d.z() <= 1e-6) return -1;
    q = camera.project(ray_d);  // distorted pixel of the ray in the depth image
  }
  if (!(q.x() > -1 && q.y() > -1 && q.x() < depth_m.cols && q.y() < depth_m.rows)) return -1;
  const int u = std::clamp(cvRound(q.x()), 0, depth_m.cols - 1);
  const int v = std::clamp(cvRound(q.y()), 0, depth_m.rows - 1);
  const float d = depth_m.at<float>(v, u);
  if (!std::isfinite(d) || d <= kMinDepthM) return -1;
  if (edge_px > 0 && on_depth_edge(depth_m, u, v, d, edge_px)) return -1;
  if (!T_depth_color) return d;
  const Eigen::Vector3d p_depthcam = ray_d * (d / ray_d.z());
  const double z = (T_depth_color->inverse() * p_depthcam).z();
  return z > kMinDepthM ? z : -1;
}

Eigen::Vector2d rolling_shutter_correct(const PinholeCamera& camera, const Eigen::Vector2d& px_undist, double row_px,
                                        const Eigen::Vector3d& rotation_rate, double line_s) {
  // The one rolling-shutter model (core/rolling_shutter.h), rotation only,
  // about the middle row. rotation_rate is the motion model's T_cur_last
  // rate, the negative of the body rate the model takes.
  RollingShutter rs;
  rs.line_s = line_s;
  rs.mid_row = 0.5 * camera.height();
  rs.omega_cam_rad_s = -rotation_rate;
  if ((rs.omega_cam_rad_s * rs.row_time_s(row_px)).norm() < 1e-12) return px_undist;
  const Eigen::Vector3d ray = rs.T_cam_camrow(row_px).linear() * camera.unproject_undistorted(px_undist, 1.0);
  if (ray.z() <= 1e-6) return px_undist;
  return camera.project_undistorted(ray);
}

void recorrect_rolling_shutter(Frame& f, const Eigen::Vector3d& rotation_rate, double line_s) {
  Features& F = f.features;
  const PinholeCamera& c = f.cam->camera;
  for (size_t i = 0; i < F.size(); ++i) {
    F.px[i] = rolling_shutter_correct(c, F.px_exposed[i], F.row_raw[i], rotation_rate, line_s);
    if (F.depth_m[i] > 0) F.u_right[i] = F.px[i].x() - f.cam->bf / F.depth_m[i];
  }
  f.grid.build(F, f.cam->min_x, f.cam->max_x, f.cam->min_y, f.cam->max_y);
}

Frame make_frame(long id, double stamp_s, const cv::Mat& bgr, const cv::Mat& depth_m, const OrbExtractor& orb,
                 std::shared_ptr<const FrameCamera> cam, const std::string& name, const CaptureMotion* motion) {
  if (bgr.empty()) throw Error(name + ": empty colour image");
  if (bgr.cols != cam->camera.width() || bgr.rows != cam->camera.height())
    throw Error(name + ": image size " + std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows) +
                " differs from the camera's " + std::to_string(cam->camera.width()) + "x" +
                std::to_string(cam->camera.height()));
  if (!depth_m.empty() && (depth_m.size() != bgr.size() || depth_m.type() != CV_32FC1))
    throw Error(name + ": depth must be CV_32F of the colour image's size");
  cv::Mat gray;
  if (bgr.channels() == 3) cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  else if (bgr.channels() == 1) gray = bgr;
  else throw Error(name + ": colour image must have 1 or 3 channels");
  if (gray.depth() != CV_8U) throw Error(name + ": colour image must be 8-bit");

  Frame f;
  f.id = id;
  f.stamp_s = stamp_s;
  f.cam = cam;
  std::vector<cv::KeyPoint> kps;
  orb.extract(gray, kps, f.features.descriptors);
  const size_t n = kps.size();
  Features& F = f.features;
  F.px.resize(n);
  F.px_exposed.resize(n);
  F.row_raw.resize(n);
  F.octave.resize(n);
  F.angle_deg.resize(n);
  F.depth_m.assign(n, -1.0);
  F.u_right.assign(n, -1.0);
  const PinholeCamera& c = cam->camera;
  const bool dist = c.has_distortion();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d raw(kps[i].pt.x, kps[i].pt.y);
    F.px[i] = dist ? c.undistort_point(raw) : raw;
    const Eigen::Vector2d px_exposed = F.px[i];
    F.px_exposed[i] = px_exposed;
    F.row_raw[i] = static_cast<float>(raw.y());
    if (motion && motion->line_s != 0)
      F.px[i] = rolling_shutter_correct(c, F.px[i], raw.y(), motion->rotation_rate, motion->line_s);
    F.octave[i] = kps[i].octave;
    F.angle_deg[i] = kps[i].angle;
    if (!depth_m.empty()) {
      // The depth image is registered to the raw colour pixels as exposed.
      const double d = lookup_depth(c, depth_m, raw, px_exposed, motion ? motion->T_depth_color : nullptr,
                                    cam->depth_edge_px);
      if (d > 0) {
        F.depth_m[i] = d;
        F.u_right[i] = F.px[i].x() - cam->bf / d;
      }
    }
  }
  f.grid.build(F, cam->min_x, cam->max_x, cam->min_y, cam->max_y);
  f.points.assign(n, nullptr);
  f.outlier.assign(n, 0);
  f.gray_small = tiny_image(gray);
  return f;
}

}  // namespace seamesh::tracking
