#pragma once
// The map-size comparison of the paper's Table II: how many primitives a
// point-cloud map (ORB-SLAM2-dense style: every valid depth pixel of every
// keyframe, back-projected) and a 1 cm voxel map of the same keyframes need,
// against the mesh.
//
// Memory is bounded: the occupied voxels are counted exactly in a sorted
// array up to kExactVoxels, and beyond it by a HyperLogLog sketch fed from
// the start (64 KB, standard error about 0.4 %), so an hour-long dive does
// not hold a voxel map to count it.
#include <array>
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

  // Distinct voxels counted exactly up to this many; beyond, estimated.
  static constexpr uint64_t kExactVoxels = uint64_t{1} << 20;

  uint64_t keyframes() const { return keyframes_; }
  uint64_t points() const { return points_; }
  // Occupied voxels: exact while voxels_exact(), the sketch's estimate after.
  uint64_t voxels() const;
  bool voxels_exact() const { return exact_; }
  // Bytes the counter holds: the exact set's buffers (released when the
  // count turns to the estimate) and the sketch.
  uint64_t memory_bytes() const;
  double voxel_size_m() const { return voxel_m_; }
  // Bytes of the uncompressed representations, for the table: a point is
  // xyz float + rgb uchar (15 bytes); a voxel is 3 int16 indices + rgb (9 bytes).
  uint64_t point_bytes() const { return points_ * 15; }
  uint64_t voxel_bytes() const { return voxels() * 9; }

 private:
  static constexpr int kSketchBits = 16;  // 2^16 registers
  void add_to_sketch(uint64_t key);

  double voxel_m_;
  uint64_t keyframes_ = 0, points_ = 0;
  bool exact_ = true;
  // While exact: the occupied voxels' packed keys, sorted and unique (8
  // bytes a voxel), merged once per keyframe.
  std::vector<uint64_t> voxels_;
  // HyperLogLog registers: the most leading zeros + 1 seen per bucket.
  std::array<uint8_t, size_t{1} << kSketchBits> sketch_{};
  std::vector<uint64_t> scratch_, merged_;
  std::vector<Eigen::Vector2f> rays_;  // per-pixel undistorted ray (x/z, y/z), row-major
};

}  // namespace seamesh
