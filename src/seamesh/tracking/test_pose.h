#pragma once
// A pose for the tracking tests: rotations about x, then y, then z (radians),
// and a translation.
#include <Eigen/Geometry>

#include "seamesh/core/pose.h"

namespace seamesh::tracking {

inline Pose test_pose(double ax, double ay, double az, const Eigen::Vector3d& t) {
  Pose T = Pose::Identity();
  T.linear() = (Eigen::AngleAxisd(ax, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(ay, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(az, Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
  T.translation() = t;
  return T;
}

}  // namespace seamesh::tracking
