#pragma once
// The map-size comparison of the paper's Table II: how many primitives a
// point-cloud map (ORB-SLAM2-dense style: every valid depth pixel of every
// keyframe, back-projected) and a 1 cm voxel map of the same keyframes need,
// against the mesh.
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/pose.h"

namespace seamesh {

class MapSizeCounter {
 public:
  explicit MapSizeCounter(double voxel_size_m = 0.01) : voxel_m_(voxel_size_m) {}

  // Adds one keyframe of the counter's camera: its valid depth pixels (depth_m CV_32F, NaN = none,
  // registered to the raw image) back-projected with `camera` and placed in
  // the world with T_world_cam.
  void add_keyframe(const PinholeCamera& camera, const cv::Mat& depth_m, const Pose& T_world_cam);

  uint64_t keyframes() const { return keyframes_; }
  uint64_t points() const { return points_; }
  uint64_t voxels() const { return voxels_.size(); }
  // Bytes the counter holds for its voxel set (8 per voxel, in one sorted array).
  uint64_t memory_bytes() const { return voxels_.capacity() * sizeof(uint64_t); }
  double voxel_size_m() const { return voxel_m_; }
  // Bytes of the uncompressed representations, for the table: a point is
  // xyz float + rgb uchar (15 bytes); a voxel is 3 int16 indices + rgb (9 bytes).
  uint64_t point_bytes() const { return points_ * 15; }
  uint64_t voxel_bytes() const { return voxels() * 9; }

 private:
  double voxel_m_;
  uint64_t keyframes_ = 0, points_ = 0;
  // The occupied voxels' packed keys, sorted and unique: 8 bytes a voxel
  // (a hash set takes about 40), merged once per keyframe.
  std::vector<uint64_t> voxels_;
  std::vector<uint64_t> scratch_, merged_;
  std::vector<Eigen::Vector2f> rays_;  // per-pixel undistorted ray (x/z, y/z), row-major
};

}  // namespace seamesh
