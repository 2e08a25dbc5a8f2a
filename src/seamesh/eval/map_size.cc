#include "seamesh/eval/map_size.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <vector>

namespace seamesh {
namespace {

// splitmix64's finaliser: the voxel keys are structured, the sketch wants
// uniform bits.
uint64_t mix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace

void MapSizeCounter::add_to_sketch(uint64_t key) {
  const uint64_t h = mix64(key);
  const size_t bucket = h >> (64 - kSketchBits);
  const uint64_t rest = h << kSketchBits;  // the other 48 bits, at the top
  const uint8_t rank = rest == 0 ? 64 - kSketchBits + 1 : static_cast<uint8_t>(__builtin_clzll(rest) + 1);
  if (rank > sketch_[bucket]) sketch_[bucket] = rank;
}

uint64_t MapSizeCounter::voxels() const {
  if (exact_) return voxels_.size();
  // HyperLogLog (Flajolet et al. 2007) with its small-range correction.
  constexpr double m = double(size_t{1} << kSketchBits);
  const double alpha = 0.7213 / (1.0 + 1.079 / m);
  double sum = 0;
  int zeros = 0;
  for (uint8_t r : sketch_) {
    sum += std::ldexp(1.0, -r);
    zeros += r == 0;
  }
  double e = alpha * m * m / sum;
  if (e <= 2.5 * m && zeros > 0) e = m * std::log(m / zeros);
  return static_cast<uint64_t>(std::llround(e));
}

uint64_t MapSizeCounter::memory_bytes() const {
  return (voxels_.capacity() + scratch_.capacity() + merged_.capacity()) * sizeof(uint64_t) + sketch_.size();
}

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
  // Neighbouring pixels mostly fall in the same voxel: a small direct-mapped
  // cache of keys already taken drops most repeats before the sort (exact:
  // it only ever drops a key it holds).
  constexpr int kCacheBits = 12;
  std::array<uint64_t, size_t{1} << kCacheBits> seen;
  seen.fill(~uint64_t{0});  // not a key: keys use 63 bits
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
      const uint64_t key = (ix << 42) | (iy << 21) | iz;
      uint64_t& slot = seen[(key * 0x9E3779B97F4A7C15ull) >> (64 - kCacheBits)];
      if (slot == key) continue;
      slot = key;
      scratch_.push_back(key);
    }
  }
  std::sort(scratch_.begin(), scratch_.end());
  scratch_.erase(std::unique(scratch_.begin(), scratch_.end()), scratch_.end());
  for (uint64_t k : scratch_) add_to_sketch(k);
  if (!exact_) return;
  merged_.clear();
  merged_.reserve(voxels_.size() + scratch_.size());
  std::set_union(voxels_.begin(), voxels_.end(), scratch_.begin(), scratch_.end(), std::back_inserter(merged_));
  voxels_.swap(merged_);
  // The swapped-out buffer is kept for the next merge; the scratch is one
  // keyframe's worth.
  if (voxels_.size() > kExactVoxels) {
    exact_ = false;
    std::vector<uint64_t>().swap(voxels_);
    std::vector<uint64_t>().swap(merged_);
  }
}

}  // namespace seamesh
