#include "seamesh/mapping/pose_interpolation.h"

#include <Eigen/Geometry>
#include <cmath>

namespace seamesh {

Pose interpolate_pose(const StampedPose& a, const StampedPose& b, double stamp_s) {
  const double dt = b.stamp_s - a.stamp_s;
  if (dt == 0.0) return a.T_world_cam;
  const double t = (stamp_s - a.stamp_s) / dt;
  // Relative rotation as an angle-axis, scaled: the geodesic, valid beyond
  // [0, 1] too (Eigen's slerp is meant for interpolation).
  const Eigen::Matrix3d Ra = a.T_world_cam.rotation(), Rb = b.T_world_cam.rotation();
  const Eigen::AngleAxisd d(Ra.transpose() * Rb);
  Pose T = Pose::Identity();
  T.linear() = Ra * Eigen::AngleAxisd(t * d.angle(), d.axis()).toRotationMatrix();
  T.translation() = (1 - t) * a.T_world_cam.translation() + t * b.T_world_cam.translation();
  return T;
}

Pose depth_time_pose(const StampedPose& previous, const StampedPose& current, double depth_stamp_s,
                     double max_gap_s) {
  const double gap = current.stamp_s - previous.stamp_s;
  if (!(gap > 0) || gap > max_gap_s) return current.T_world_cam;
  return interpolate_pose(previous, current, depth_stamp_s);
}

}  // namespace seamesh
