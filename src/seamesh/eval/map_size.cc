#include "seamesh/eval/map_size.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace seamesh {

void MapSizeCounter::add_keyframe(const PinholeCamera& camera, const cv::Mat& depth_m, const Pose& T_world_cam) {
  ++keyframes_;
  // Undistorted rays of every pixel, computed on the first keyframe (one
  // counter serves one camera).
  const int w = depth_m.cols, h = depth_m.rows;
  if (rays_.size() != (size_t)w * h) {
    rays_.resize((size_t)w * h);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const Eigen::Vector3d p = camera.unproject(Eigen::Vector2d(u, v), 1.0);
        rays_[(size_t)v * w + u] = Eigen::Vector2f((float)p.x(), (float)p.y());
      }
  }
  const std::vector<Eigen::Vector2f>& rays = rays_;
  const Eigen::Matrix3f R = T_world_cam.linear().cast<float>();
  const Eigen::Vector3f t = T_world_cam.translation().cast<float>();
  const float inv = (float)(1.0 / voxel_m_);
  scratch_.clear();
  for (int v = 0; v < h; ++v) {
    const float* d = depth_m.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      const float z = d[u];
      if (!std::isfinite(z)) continue;
      ++points_;
      const Eigen::Vector2f& r = rays[(size_t)v * w + u];
      const Eigen::Vector3f p = R * Eigen::Vector3f(r.x() * z, r.y() * z, z) + t;
      // 21 bits per axis (+-10 km at 1 cm) packed into one key.
      const uint64_t ix = (uint64_t)((int64_t)std::floor(p.x() * inv) + (1 << 20)) & 0x1FFFFF;
      const uint64_t iy = (uint64_t)((int64_t)std::floor(p.y() * inv) + (1 << 20)) & 0x1FFFFF;
      const uint64_t iz = (uint64_t)((int64_t)std::floor(p.z() * inv) + (1 << 20)) & 0x1FFFFF;
      scratch_.push_back((ix << 42) | (iy << 21) | iz);
    }
  }
  std::sort(scratch_.begin(), scratch_.end());
  scratch_.erase(std::unique(scratch_.begin(), scratch_.end()), scratch_.end());
  merged_.resize(voxels_.size() + scratch_.size());
  merged_.erase(std::set_union(voxels_.begin(), voxels_.end(), scratch_.begin(), scratch_.end(), merged_.begin()),
                merged_.end());
  voxels_.swap(merged_);
  // The swapped-out buffer is kept for the next merge; the scratch is one
  // keyframe's worth.
}

}  // namespace seamesh
