#pragma once
// The one pose type of seamesh, and its conversions.
//
// A pose is an Eigen::Isometry3d named after the frames it maps between:
// T_world_cam maps points in the camera frame to the world frame,
// p_world = T_world_cam * p_cam. TUM and KITTI files store T_world_cam.
#include <Eigen/Geometry>
#include <array>
#include <vector>

namespace seamesh {

using Pose = Eigen::Isometry3d;

// A pose with its timestamp in seconds.
struct StampedPose {
  double stamp_s = 0.0;
  Pose T_world_cam = Pose::Identity();
};
using Trajectory = std::vector<StampedPose>;

// Builds a pose from a translation and a unit quaternion. The quaternion is
// normalised; a zero quaternion is rejected by the caller (see trajectory_io).
Pose make_pose(const Eigen::Vector3d& t, const Eigen::Quaterniond& q);

// A quaternion read from text (a file, the command line) whose norm is further
// than this from 1 is not a rotation written with rounding (text carries 4 to
// 9 digits): it is refused.
constexpr double kMaxQuaternionNormError = 0.1;
// |q| without overflow (huge components normalised silently became the
// identity); not finite when a component is not.
double quaternion_norm(double qw, double qx, double qy, double qz);
// |q| is finite and within kMaxQuaternionNormError of 1.
bool is_rotation_quaternion(double qw, double qx, double qy, double qz);

// TUM order: tx ty tz qx qy qz qw (quaternion x y z w).
std::array<double, 7> pose_to_tum(const Pose& T);
Pose pose_from_tum(const std::array<double, 7>& v);

// KITTI order: the top 3x4 block of the 4x4 matrix, row-major.
std::array<double, 12> pose_to_kitti(const Pose& T);
// Re-orthonormalises the rotation (KITTI files carry ~1e-6 rounding).
Pose pose_from_kitti(const std::array<double, 12>& v);

// Rotation angle of R in radians, in [0, pi].
double rotation_angle_rad(const Eigen::Matrix3d& R);

// The rotation by the rotation vector w (axis times angle, radians): Exp of
// so(3). Below 1e-12 rad, its first-order form I + [w]x.
Eigen::Matrix3d rotation_exp(const Eigen::Vector3d& w);
// Its inverse: the rotation vector of R, angle in [0, pi].
Eigen::Vector3d rotation_log(const Eigen::Matrix3d& R);

// T to the power s on SE(3), exp(s log T): the motion T repeated s times at
// a constant twist (s = 2: T * T; s = 0.5: the halfway motion). Any real s.
Pose pose_power(const Pose& T, double s);

// Nearest rotation matrix (SVD projection), with det = +1.
Eigen::Matrix3d orthonormalize(const Eigen::Matrix3d& M);

}  // namespace seamesh
