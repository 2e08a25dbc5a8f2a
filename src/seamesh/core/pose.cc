#include "seamesh/core/pose.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace seamesh {

Pose make_pose(const Eigen::Vector3d& t, const Eigen::Quaterniond& q) {
  Pose T = Pose::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = t;
  return T;
}

double quaternion_norm(double qw, double qx, double qy, double qz) {
  return Eigen::Vector4d(qw, qx, qy, qz).stableNorm();
}

bool is_rotation_quaternion(double qw, double qx, double qy, double qz) {
  const double n = quaternion_norm(qw, qx, qy, qz);
  return std::isfinite(n) && std::abs(n - 1.0) <= kMaxQuaternionNormError;
}

std::array<double, 7> pose_to_tum(const Pose& T) {
  Eigen::Quaterniond q(T.rotation());
  q.normalize();
  // Keep qw >= 0 so that written files are canonical.
  if (q.w() < 0) q.coeffs() *= -1.0;
  const Eigen::Vector3d t = T.translation();
  return {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
}

Pose pose_from_tum(const std::array<double, 7>& v) {
  return make_pose(Eigen::Vector3d(v[0], v[1], v[2]),
                   Eigen::Quaterniond(v[6], v[3], v[4], v[5]));
}

std::array<double, 12> pose_to_kitti(const Pose& T) {
  std::array<double, 12> out{};
  const Eigen::Matrix4d M = T.matrix();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) out[r * 4 + c] = M(r, c);
  return out;
}

Pose pose_from_kitti(const std::array<double, 12>& v) {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = v[r * 4 + c];
    t(r) = v[r * 4 + 3];
  }
  Pose T = Pose::Identity();
  T.linear() = orthonormalize(R);
  T.translation() = t;
  return T;
}

double rotation_angle_rad(const Eigen::Matrix3d& R) {
  // atan2 of sin and cos is accurate near 0 and pi, where acos of the trace is not.
  const Eigen::Vector3d w(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  return std::atan2(0.5 * w.norm(), std::clamp((R.trace() - 1.0) * 0.5, -1.0, 1.0));
}

Eigen::Matrix3d rotation_exp(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-12) {
    Eigen::Matrix3d R;
    R << 1, -w.z(), w.y(), w.z(), 1, -w.x(), -w.y(), w.x(), 1;
    return R;
  }
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

Eigen::Vector3d rotation_log(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

namespace {
// The left Jacobian of SO(3), V(w) = I + (1 - cos a)/a^2 [w]x + (a - sin a)/a^3 [w]x^2:
// the translation of exp(w, rho) on SE(3) is V(w) rho.
Eigen::Matrix3d so3_left_jacobian(const Eigen::Vector3d& w) {
  const double a = w.norm();
  Eigen::Matrix3d W;
  W << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  if (a < 1e-8) return Eigen::Matrix3d::Identity() + 0.5 * W;
  return Eigen::Matrix3d::Identity() + (1 - std::cos(a)) / (a * a) * W + (a - std::sin(a)) / (a * a * a) * W * W;
}
}  // namespace

Pose pose_power(const Pose& T, double s) {
  const Eigen::Vector3d w = rotation_log(T.linear());
  const Eigen::Vector3d rho = so3_left_jacobian(w).inverse() * T.translation();
  Pose out = Pose::Identity();
  out.linear() = rotation_exp(s * w);
  out.translation() = so3_left_jacobian(s * w) * (s * rho);
  return out;
}

Eigen::Matrix3d orthonormalize(const Eigen::Matrix3d& M) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) S(2, 2) = -1;
  return svd.matrixU() * S * svd.matrixV().transpose();
}

}  // namespace seamesh
