#pragma once
// Camera poses for rendering a mesh from chosen viewpoints (`seamesh
// render`): a pose written as text, a camera looking at a point, and the
// frontal view of a printed marker (the marker legibility check of issue 20).
//
// Conventions as everywhere in seamesh: T_world_cam maps camera points to the
// world (p_world = T_world_cam * p_cam); camera x right, y down, z forward.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/pose.h"

namespace seamesh {

// Parses "tx ty tz qx qy qz qw" (TUM order, whitespace-separated) into
// T_world_cam. `what` names the text's origin for messages (e.g. "--pose").
// Throws Error naming `what` for a wrong number of fields, a field that is
// not a finite number, or a quaternion whose norm is not 1 within 0.1
// (the tolerance of trajectory files, io/trajectory_io.h).
Pose parse_pose_text(const std::string& text, const std::string& what);

// Parses "x y z" into a finite vector. Throws Error naming `what` otherwise.
Eigen::Vector3d parse_point_text(const std::string& text, const std::string& what);

// The camera at `from_world` whose optical axis points at `at_world`, rolled
// so that `up_world` appears up in the image (camera -y as close to it as the
// view direction allows). Without `up_world`, the world axis least aligned
// with the view direction among +z, -y, +x is used (z-up synthetic worlds;
// SLAM worlds, whose first camera has y down; then any): a camera looking
// straight down a z-up world therefore gets -y up in the image. Throws Error
// when from == at (within 1e-9 m) or when the given up is parallel to the
// view direction (within 1e-6 rad).
Pose look_at_pose(const Eigen::Vector3d& from_world, const Eigen::Vector3d& at_world,
                  const std::optional<Eigen::Vector3d>& up_world = std::nullopt);

// One printed marker face as `seamesh synth` writes it to markers.csv
// (synth/props.h): the centre of the labelled face, its outward normal, the
// direction in which its text reads, and the face's extent along text_right
// (width) and across it (height), world frame, metres.
struct MarkerFace {
  std::string kind, label, code;
  Eigen::Vector3d center_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_world = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d text_right_world = Eigen::Vector3d::UnitX();
  double width_m = 0, height_m = 0;
  // The four corners, counter-clockwise seen from outside.
  std::vector<Eigen::Vector3d> corners_world() const;
};

// Reads markers.csv (header `kind,label,code,x,y,z,nx,ny,nz,right_x,right_y,
// right_z,width_m,height_m`, one marker per line). Normal and text direction
// are normalised. Throws IoError naming the file and line for a missing
// file, a wrong header, a wrong column count, a non-number, a zero or
// non-finite direction, or a text direction not perpendicular to the normal
// (within 0.05 of cosine).
std::vector<MarkerFace> read_markers_csv(const std::string& path);

// The camera `distance_m` in front of the marker face, on its normal through
// its centre, looking straight at it with the text upright and reading left
// to right in the image. Throws Error when distance_m <= 0.
Pose frontal_marker_pose(const MarkerFace& marker, double distance_m);

// Whether `camera` at T_world_cam sees the whole marker face: all four
// corners in front of the camera, within max_range_m (along the optical
// axis), and inside the image; and the face turned towards the camera (its
// normal within max_angle_deg of the direction to the camera). Occlusion by
// other geometry is not considered.
bool marker_in_view(const MarkerFace& marker, const PinholeCamera& camera, const Pose& T_world_cam,
                    double max_range_m, double max_angle_deg);

}  // namespace seamesh
