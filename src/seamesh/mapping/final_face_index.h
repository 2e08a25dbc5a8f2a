#pragma once
// The index of final faces (MappingOptions::revisit): faces that have left
// the sliding window, by the voxel of their centroid, so that a frame that
// sees those voxels again can bring them back. A lookup costs the voxels
// asked for, not the size of the map.
#include <Eigen/Core>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace seamesh {

class FinalFaceIndex {
 public:
  // Cubic voxels of cell_m metres (> 0), world frame. Coordinates are
  // clamped to +-2^20 cells per axis.
  explicit FinalFaceIndex(double cell_m);

  // The key of the voxel that holds p_world.
  uint64_t cell_key(const Eigen::Vector3d& p_world) const;

  // Lists face `id` (>= 0) in the voxel of its centroid. A face already
  // listed stays where it is (use move()).
  void insert(int id, const Eigen::Vector3d& centroid_world);
  // Face `id`'s centroid moved: it is listed in the voxel it is in now. An
  // unlisted face is ignored.
  void move(int id, const Eigen::Vector3d& centroid_world);

  // Face `id` is no longer listed (it was removed from the map). An
  // unlisted face is ignored.
  void erase(int id);

  bool contains(int id) const;
  bool empty() const { return cells_.empty(); }
  // Number of listed faces.
  size_t size() const { return size_; }

  // The faces listed in the voxels that hold any of `points_world`: voxel by
  // voxel in increasing key order, each voxel's faces in the order they were
  // listed there. Each face at most once.
  std::vector<int> faces_in_cells_of(const std::vector<Eigen::Vector3d>& points_world) const;
  // The same over the voxels within `ring` voxels (per axis) of those that
  // hold `points_world`: (2 ring + 1)^3 voxels around each. ring >= 0.
  std::vector<int> faces_in_cells_around(const std::vector<Eigen::Vector3d>& points_world, int ring) const;
  // The keys of those voxels, increasing, each once; and the faces listed
  // in voxels of given keys (as faces_in_cells_of orders them).
  std::vector<uint64_t> keys_around(const std::vector<Eigen::Vector3d>& points_world, int ring) const;
  std::vector<int> faces_in_keys(std::vector<uint64_t> keys) const;

 private:
  double cell_m_;
  std::unordered_map<uint64_t, std::vector<int>> cells_;
  std::vector<uint64_t> cell_of_;  // per face id: its voxel, when listed
  std::vector<bool> listed_;       // per face id
  size_t size_ = 0;
};

}  // namespace seamesh
