#pragma once
// Pose at a stamp between (or just beyond) two stamped poses, for the depth
// image's own time: Kinect-style RGB-D sensors capture colour and depth a
// few milliseconds apart, which during a fast rotation moves the scene by
// several pixels. Mapping back-projects depth with the pose at
// the depth stamp and textures with the pose at the colour stamp.
#include "seamesh/core/pose.h"

namespace seamesh {

// Constant-velocity pose at stamp_s from a and b (a.stamp_s != b.stamp_s):
// rotation along the geodesic from a to b (angle scaled by t), translation
// linear, t = (stamp_s - a.stamp_s) / (b.stamp_s - a.stamp_s). t in [0, 1]
// interpolates; t outside extrapolates (use it only a few tens of ms past the
// poses). Returns a's pose when the stamps are equal.
Pose interpolate_pose(const StampedPose& a, const StampedPose& b, double stamp_s);

// The pose of the camera when the depth image was taken, from the colour
// pose of this frame and of the previous frame (constant velocity): what the
// pipeline, which tracks at colour stamps only, passes as
// MapperInput::T_world_cam_depth. Returns `current`'s pose when `previous`
// is not older than it, or when the gap between the two frames exceeds
// max_gap_s (a lost or skipped stretch says nothing about the velocity).
Pose depth_time_pose(const StampedPose& previous, const StampedPose& current, double depth_stamp_s,
                     double max_gap_s = 0.1);

}  // namespace seamesh
