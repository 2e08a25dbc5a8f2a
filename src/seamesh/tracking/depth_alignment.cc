#include "seamesh/tracking/depth_alignment.h"

#include <cmath>
#include <limits>

#include "seamesh/core/error.h"

namespace seamesh::tracking {
namespace {
constexpr float kMinDepthM = 0.05f;
// Neighbouring nodes further apart in depth than this (+ the share of the
// depth) are on two surfaces: the node gets no normal.
constexpr float kEdgeAbsM = 0.03f, kEdgeRel = 0.03f;
const float kNaN = std::numeric_limits<float>::quiet_NaN();
}  // namespace

int DepthGrid::node_at(const Eigen::Vector2d& px) const {
  const int c = static_cast<int>(std::floor(px.x() / step));
  const int r = static_cast<int>(std::floor(px.y() / step));
  if (!(px.x() >= 0) || !(px.y() >= 0) || c >= cols || r >= rows) return -1;
  return r * cols + c;
}

DepthGridBuilder::DepthGridBuilder(const PinholeCamera& camera, int step)
    : step_(step), width_(camera.width()), height_(camera.height()) {
  if (step < 1) throw Error("DepthGridBuilder: step must be at least 1 (got " + std::to_string(step) + ")");
  cols_ = width_ / step;
  rows_ = height_ / step;
  ray_.resize(static_cast<size_t>(cols_) * rows_);
  for (int r = 0; r < rows_; ++r)
    for (int c = 0; c < cols_; ++c) {
      // The node stands for its cell and reads the depth at the cell's middle pixel.
      const Eigen::Vector2d px(c * step + step / 2, r * step + step / 2);
      const Eigen::Vector3d x = camera.unproject(px, 1.0);
      ray_[r * cols_ + c] = Eigen::Vector2f(static_cast<float>(x.x()), static_cast<float>(x.y()));
    }
}

DepthGrid DepthGridBuilder::build(const cv::Mat& depth_m, const Pose* T_depth_color, int stride) const {
  DepthGrid g;
  if (depth_m.empty()) return g;
  if (depth_m.type() != CV_32FC1 || depth_m.cols != width_ || depth_m.rows != height_)
    throw Error("DepthGridBuilder: the depth image must be CV_32F and " + std::to_string(width_) + "x" +
                std::to_string(height_));
  stride = std::max(stride, 1);
  g.step = step_;
  g.cols = cols_;
  g.rows = rows_;
  g.point.assign(ray_.size(), Eigen::Vector3f::Constant(kNaN));
  g.normal.assign(ray_.size(), Eigen::Vector3f::Constant(kNaN));
  Eigen::Matrix3f R = Eigen::Matrix3f::Identity();
  Eigen::Vector3f t = Eigen::Vector3f::Zero();
  if (T_depth_color) {  // depth-stamp frame -> colour-stamp frame
    R = T_depth_color->linear().transpose().cast<float>();
    t = -(R * T_depth_color->translation().cast<float>());
  }
  const int half = step_ / 2;
  auto lift = [&](int r, int c) {
    const int i = r * cols_ + c;
    if (std::isfinite(g.point[i].x())) return;
    const float d = depth_m.ptr<float>(r * step_ + half)[c * step_ + half];
    if (!(d > kMinDepthM) || !std::isfinite(d)) return;
    const Eigen::Vector2f& x = ray_[i];
    g.point[i] = R * Eigen::Vector3f(x.x() * d, x.y() * d, d) + t;
  };
  // The nodes that get a normal (all, or a model's) and their four neighbours.
  const int first = stride > 1 ? stride / 2 : 1;
  if (stride == 1) {
    for (int r = 0; r < rows_; ++r)
      for (int c = 0; c < cols_; ++c) lift(r, c);
  } else {
    for (int r = first; r + 1 < rows_; r += stride)
      for (int c = first; c + 1 < cols_; c += stride) {
        lift(r, c);
        lift(r - 1, c);
        lift(r + 1, c);
        lift(r, c - 1);
        lift(r, c + 1);
      }
  }
  auto valid = [&](int i) { return std::isfinite(g.point[i].x()); };
  for (int r = first; r + 1 < rows_; r += stride)
    for (int c = first; c + 1 < cols_; c += stride) {
      const int i = r * cols_ + c;
      if (!valid(i)) continue;
      const int nb[4] = {i - 1, i + 1, i - cols_, i + cols_};
      bool ok = true;
      const float z = g.point[i].z(), gap = kEdgeAbsM + kEdgeRel * z;
      for (int k : nb) ok = ok && valid(k) && std::abs(g.point[k].z() - z) <= gap;
      if (!ok) continue;
      Eigen::Vector3f n = (g.point[nb[1]] - g.point[nb[0]]).cross(g.point[nb[3]] - g.point[nb[2]]);
      const float len = n.norm();
      if (!(len > 0)) continue;
      n /= len;
      if (n.dot(g.point[i]) > 0) n = -n;
      g.normal[i] = n;
    }
  return g;
}

void set_model(DepthConstraint& c, const DepthGrid& grid, const Pose& T_cam_world, int stride) {
  c.model_world.clear();
  c.model_normal_world.clear();
  if (grid.empty() || stride < 1) return;
  const Pose T_world_cam = T_cam_world.inverse();
  for (int r = stride / 2; r < grid.rows; r += stride)
    for (int col = stride / 2; col < grid.cols; col += stride) {
      const int i = r * grid.cols + col;
      if (!std::isfinite(grid.normal[i].x())) continue;
      c.model_world.push_back(T_world_cam * grid.point[i].cast<double>());
      c.model_normal_world.push_back(T_world_cam.linear() * grid.normal[i].cast<double>());
    }
}

std::vector<DepthPair> associate(const DepthConstraint& c, const Pose& T_cam_world, const Pose& T_start) {
  std::vector<DepthPair> pairs;
  if (!c.camera || !c.frame || c.frame->empty() || !(c.sigma_m > 0)) return pairs;
  pairs.reserve(c.model_world.size());
  const DepthGrid& g = *c.frame;
  for (size_t k = 0; k < c.model_world.size(); ++k) {
    const Eigen::Vector3d P = T_cam_world * c.model_world[k];
    if (!(P.z() > kMinDepthM)) continue;
    const int i = g.node_at(c.camera->project(P));
    if (i < 0 || !std::isfinite(g.normal[i].x())) continue;
    const Eigen::Vector3d y = g.point[i].cast<double>(), n = g.normal[i].cast<double>();
    if (std::abs(P.z() - y.z()) > c.max_gap_abs_m + c.max_gap_rel * y.z()) continue;
    if ((T_cam_world.linear() * c.model_normal_world[k]).dot(n) < c.min_normal_cos) continue;
    const double z = std::max(y.z(), 0.5);
    pairs.push_back({T_start * c.model_world[k], y, n, 1.0 / (c.sigma_m * z * z)});
  }
  return pairs;
}

}  // namespace seamesh::tracking
