#include "seamesh/mapping/pose_refiner.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

// The measured surface at a raw pixel position: the depth, bilinear between
// the four pixels around it (exact on a plane, so the pair lies on the
// point's own ray), and the normal from central differences (pinhole
// back-projection: the distortion tilts a normal by far less than the
// normal test's tolerance). False where one of the 4x4 pixels around it is
// invalid or they span a depth edge.
bool surface_at(const cv::Mat& depth, const PinholeCamera& cam, const Eigen::Vector2d& px, const PoseRefineOptions& o,
                float* d_out, Eigen::Vector3d* n_out) {
  const int x = static_cast<int>(std::floor(px.x())), y = static_cast<int>(std::floor(px.y()));
  if (x < 1 || y < 1 || x >= depth.cols - 2 || y >= depth.rows - 2) return false;
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (int dy = -1; dy <= 2; ++dy) {
    const float* row = depth.ptr<float>(y + dy);
    for (int dx = -1; dx <= 2; ++dx) {
      const float v = row[x + dx];
      if (!(v > 0) || !std::isfinite(v)) return false;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  const float fx = static_cast<float>(px.x() - x), fy = static_cast<float>(px.y() - y);
  const float* r0 = depth.ptr<float>(y);
  const float* r1 = depth.ptr<float>(y + 1);
  const float d = (1 - fy) * ((1 - fx) * r0[x] + fx * r0[x + 1]) + fy * ((1 - fx) * r1[x] + fx * r1[x + 1]);
  if (hi - lo > o.depth_edge_m + 0.03f * d) return false;
  const auto P = [&](int u, int v) {
    const double z = depth.at<float>(v, u);
    return Eigen::Vector3d((u - cam.cx()) / cam.fx() * z, (v - cam.cy()) / cam.fy() * z, z);
  };
  const Eigen::Vector3d n = (P(x + 1, y) - P(x - 1, y)).cross(P(x, y + 1) - P(x, y - 1));
  const double len = n.norm();
  if (!(len > 0)) return false;
  *d_out = d;
  *n_out = n / len;
  return true;
}

// Bilinear grey value and its gradient (central differences, bilinear) at
// a raw pixel position; false near the border.
bool gray_at(const cv::Mat& g, const Eigen::Vector2d& px, double* v, Eigen::Vector2d* grad) {
  const int x = static_cast<int>(std::floor(px.x())), y = static_cast<int>(std::floor(px.y()));
  if (x < 1 || y < 1 || x >= g.cols - 2 || y >= g.rows - 2) return false;
  const double fx = px.x() - x, fy = px.y() - y;
  const auto I = [&](int u, int w) { return static_cast<double>(g.at<uint8_t>(w, u)); };
  const auto bil = [&](int u, int w) {
    return (1 - fy) * ((1 - fx) * I(u, w) + fx * I(u + 1, w)) + fy * ((1 - fx) * I(u, w + 1) + fx * I(u + 1, w + 1));
  };
  *v = bil(x, y);
  *grad = Eigen::Vector2d(0.5 * (bil(x + 1, y) - bil(x - 1, y)), 0.5 * (bil(x, y + 1) - bil(x, y - 1)));
  return true;
}

}  // namespace

PoseRefineResult refine_pose_to_model(const std::vector<ModelPoint>& model, const cv::Mat& depth_m,
                                      const PinholeCamera& camera, const Pose& T_world_cam_predicted,
                                      const PoseRefineOptions& o, const cv::Mat& gray) {
  if (depth_m.type() != CV_32FC1 || depth_m.cols != camera.width() || depth_m.rows != camera.height())
    throw Error(fmt::format("refine_pose_to_model: the depth image must be CV_32F {}x{}", camera.width(),
                            camera.height()));
  if (!gray.empty() && (gray.type() != CV_8UC1 || gray.size() != depth_m.size()))
    throw Error("refine_pose_to_model: the grey image must be CV_8U of the depth image's size");
  PoseRefineResult res;
  res.T_world_cam = T_world_cam_predicted;
  if (static_cast<int>(model.size()) < o.min_points) return res;
  const bool photometric = !gray.empty() && o.photometric_sigma > 0;
  double gain = 1.0;  // the frame's exposure against the model's colours, from the first iteration's pairs
  // Photometric residuals in units of photometric_sigma, scaled to the
  // geometric ones' units (huber_m) before both are normalised below.
  const double ratio_p = (o.huber_m * o.huber_m) / (o.photometric_sigma * o.photometric_sigma);

  const Pose T_cam_world_predicted = T_world_cam_predicted.inverse();
  Eigen::Matrix3d R = T_cam_world_predicted.linear();
  Eigen::Vector3d t = T_cam_world_predicted.translation();
  Eigen::Matrix<double, 6, 1> prior_w;
  prior_w << Eigen::Vector3d::Constant(1.0 / (o.sigma_t_m * o.sigma_t_m)),
      Eigen::Vector3d::Constant(1.0 / (o.sigma_r_rad * o.sigma_r_rad));
  for (int it = 0; it < o.iterations; ++it) {
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero(), Hp = H;
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero(), gpv = g;
    std::vector<double> ratios;
    double sse = 0;
    int n = 0;
    for (const ModelPoint& m : model) {
      const Eigen::Vector3d p = R * m.p_world + t;
      if (p.z() < 1e-3) continue;
      const Eigen::Vector2d u = camera.project(p);
      float d = 0;
      Eigen::Vector3d n_meas;
      if (!surface_at(depth_m, camera, u, o, &d, &n_meas)) continue;
      if (std::abs(p.z() - d) > o.max_gap_abs_m + o.max_gap_rel * d) continue;
      const Eigen::Vector3d nc = R * m.n_world;
      // Another surface (the model point hidden behind this one, or beside it at an edge).
      if (std::abs(nc.dot(n_meas)) < o.min_normal_cos) continue;
      const Eigen::Vector3d X = p * (d / p.z());
      const double r = nc.dot(p - X);
      // d r / d(v, w) for p' = Exp(w) p + v, X held: (n, p x n).
      Eigen::Matrix<double, 6, 1> J;
      J << nc, p.cross(nc);
      const double a = std::abs(r);
      const double w = a <= o.huber_m ? 1.0 : o.huber_m / a;
      H.noalias() += w * J * J.transpose();
      g.noalias() += w * r * J;
      sse += r * r;
      ++n;
      if (!photometric || !std::isfinite(m.intensity)) continue;
      double I = 0;
      Eigen::Vector2d grad;
      if (!gray_at(gray, u, &I, &grad)) continue;
      if (it == 0) {
        if (m.intensity > 8) ratios.push_back(I / m.intensity);
        continue;  // the gain is not known yet: the first step is geometric
      }
      // d u / d p by differences (the distortion included).
      const double h = 1e-4 * p.z();
      Eigen::Matrix<double, 2, 3> Ju;
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d q = p;
        q[k] += h;
        Ju.col(k) = (camera.project(q) - u) / h;
      }
      const Eigen::Matrix<double, 1, 3> gp = grad.transpose() * Ju;
      Eigen::Matrix<double, 6, 1> Jp;
      Jp << gp.transpose(), p.cross(gp.transpose());  // d p / d w = -[p]x: gp . (w x p) = w . (p x gp)
      const double rp = I - gain * m.intensity;
      const double ap = std::abs(rp);
      const double wp = (ap <= o.photometric_sigma ? 1.0 : o.photometric_sigma / ap) * ratio_p;
      Hp.noalias() += wp * Jp * Jp.transpose();
      gpv.noalias() += wp * rp * Jp;
    }
    if (it == 0 && photometric && ratios.size() >= 20) {
      std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
      gain = ratios[ratios.size() / 2];
    }
    res.points = n;
    if (n < o.min_points) return PoseRefineResult{T_world_cam_predicted, false, n, 0, 0, 0, 0};
    const double rms = std::sqrt(sse / n);
    if (it == 0) res.rms_before_m = rms;
    res.rms_after_m = rms;
    // The prior on the correction so far, (v_tot, w_tot) of T_cam_world = (Exp(w_tot) R_pred, Exp(w_tot) t_pred + v_tot),
    // to first order additive in the step.
    const Eigen::Matrix3d R_delta = R * T_cam_world_predicted.linear().transpose();
    Eigen::Matrix<double, 6, 1> xi_tot;
    xi_tot << t - R_delta * T_cam_world_predicted.translation(), rotation_log(R_delta);
    // Residuals are in metres, the prior in units of its sigma: both as chi2.
    const double s2 = 1.0 / (o.huber_m * o.huber_m);
    H = (H + Hp) * s2;
    g = (g + gpv) * s2;
    H.diagonal() += prior_w;
    g += prior_w.cwiseProduct(xi_tot);
    const Eigen::Matrix<double, 6, 1> step = -H.ldlt().solve(g);
    if (!step.allFinite()) return PoseRefineResult{T_world_cam_predicted, false, n, 0, 0, 0, 0};
    const Eigen::Matrix3d dR = rotation_exp(step.tail<3>());
    R = dR * R;
    t = dR * t + step.head<3>();
    // Converged; but not before the photometric residuals (from the second
    // iteration on) have had their say.
    if (step.norm() < 1e-7 && !(photometric && it == 0)) break;
  }
  Pose T_cam_world = Pose::Identity();
  T_cam_world.linear() = R;
  T_cam_world.translation() = t;
  const Pose T_world_cam = T_cam_world.inverse();
  res.correction_m = (T_world_cam.translation() - T_world_cam_predicted.translation()).norm();
  res.correction_rad = rotation_angle_rad(T_world_cam.linear() * T_world_cam_predicted.linear().transpose());
  if (res.correction_m > o.max_step_m || res.correction_rad > o.max_step_rad) {
    res.T_world_cam = T_world_cam_predicted;
    return res;
  }
  res.T_world_cam = T_world_cam;
  res.applied = true;
  return res;
}

}  // namespace seamesh
