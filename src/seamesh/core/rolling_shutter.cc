#include "seamesh/core/rolling_shutter.h"

#include <cmath>

namespace seamesh {

Pose RollingShutter::T_cam_camrow(double row) const {
  Pose T = Pose::Identity();
  if (line_s == 0.0) return T;
  const double tau = row_time_s(row);
  T.linear() = rotation_exp(omega_cam_rad_s * tau);
  T.translation() = v_cam_m_s * tau;
  return T;
}

void camera_velocity(const Pose& T_world_a, double stamp_a_s, const Pose& T_world_b, double stamp_b_s,
                     Eigen::Vector3d* omega_cam_rad_s, Eigen::Vector3d* v_cam_m_s, double max_dt_s) {
  const double dt = stamp_b_s - stamp_a_s;
  Eigen::Vector3d w = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  if (dt > 0 && dt <= max_dt_s) {
    const Eigen::Matrix3d Ra = T_world_a.rotation();
    const Eigen::AngleAxisd d(Ra.transpose() * T_world_b.rotation());
    w = d.axis() * (d.angle() / dt);
    v = Ra.transpose() * (T_world_b.translation() - T_world_a.translation()) / dt;
  }
  if (omega_cam_rad_s) *omega_cam_rad_s = w;
  if (v_cam_m_s) *v_cam_m_s = v;
}

}  // namespace seamesh
