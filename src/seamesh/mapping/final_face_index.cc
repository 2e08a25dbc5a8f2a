#include "seamesh/mapping/final_face_index.h"

#include <algorithm>
#include <cmath>

#include "seamesh/core/error.h"

namespace seamesh {

FinalFaceIndex::FinalFaceIndex(double cell_m) : cell_m_(cell_m) {}

uint64_t FinalFaceIndex::cell_key(const Eigen::Vector3d& p) const {
  uint64_t key = 0;
  for (int k = 0; k < 3; ++k) {
    const int64_t c = static_cast<int64_t>(std::floor(p[k] / cell_m_)) + (int64_t{1} << 20);
    key = (key << 21) | (static_cast<uint64_t>(std::clamp<int64_t>(c, 0, (int64_t{1} << 21) - 1)));
  }
  return key;
}

bool FinalFaceIndex::contains(int id) const {
  return id >= 0 && static_cast<size_t>(id) < listed_.size() && listed_[static_cast<size_t>(id)];
}

void FinalFaceIndex::insert(int id, const Eigen::Vector3d& centroid_world) {
  SEAMESH_CHECK(id >= 0, "final face index: negative face id");
  if (contains(id)) return;
  const size_t i = static_cast<size_t>(id);
  if (listed_.size() <= i) {
    listed_.resize(i + 1, false);
    cell_of_.resize(i + 1, 0);
  }
  listed_[i] = true;
  cell_of_[i] = cell_key(centroid_world);
  cells_[cell_of_[i]].push_back(id);
  ++size_;
}

void FinalFaceIndex::erase(int id) {
  if (!contains(id)) return;
  const size_t i = static_cast<size_t>(id);
  const auto cell = cells_.find(cell_of_[i]);
  if (cell != cells_.end()) {
    std::vector<int>& ids = cell->second;
    const auto it = std::find(ids.begin(), ids.end(), id);
    if (it != ids.end()) ids.erase(it);  // keeps the listing order of the others
    if (ids.empty()) cells_.erase(cell);
  }
  listed_[i] = false;
  --size_;
}

void FinalFaceIndex::move(int id, const Eigen::Vector3d& centroid_world) {
  if (!contains(id)) return;
  const size_t i = static_cast<size_t>(id);
  const uint64_t key = cell_key(centroid_world);
  if (key == cell_of_[i]) return;
  std::vector<int>& old = cells_[cell_of_[i]];
  const auto it = std::find(old.begin(), old.end(), id);
  if (it != old.end()) {
    *it = old.back();
    old.pop_back();
  }
  if (old.empty()) cells_.erase(cell_of_[i]);
  cell_of_[i] = key;
  cells_[key].push_back(id);
}

std::vector<int> FinalFaceIndex::faces_in_keys(std::vector<uint64_t> keys) const {
  std::vector<int> out;
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  for (uint64_t key : keys) {
    const auto it = cells_.find(key);
    if (it != cells_.end()) out.insert(out.end(), it->second.begin(), it->second.end());
  }
  return out;
}

std::vector<int> FinalFaceIndex::faces_in_cells_of(const std::vector<Eigen::Vector3d>& points_world) const {
  if (cells_.empty()) return {};
  std::vector<uint64_t> keys;
  keys.reserve(points_world.size());
  for (const Eigen::Vector3d& p : points_world) keys.push_back(cell_key(p));
  return faces_in_keys(std::move(keys));
}

std::vector<uint64_t> FinalFaceIndex::keys_around(const std::vector<Eigen::Vector3d>& points_world, int ring) const {
  SEAMESH_CHECK(ring >= 0, "final face index: negative ring");
  // One point per voxel first, then its neighbours.
  std::vector<std::pair<uint64_t, size_t>> centre;
  centre.reserve(points_world.size());
  for (size_t i = 0; i < points_world.size(); ++i) centre.push_back({cell_key(points_world[i]), i});
  std::sort(centre.begin(), centre.end());
  centre.erase(std::unique(centre.begin(), centre.end(), [](const auto& a, const auto& b) { return a.first == b.first; }),
               centre.end());
  std::vector<uint64_t> keys;
  keys.reserve(centre.size() * static_cast<size_t>((2 * ring + 1) * (2 * ring + 1) * (2 * ring + 1)));
  for (const auto& [key, i] : centre)
    for (int dz = -ring; dz <= ring; ++dz)
      for (int dy = -ring; dy <= ring; ++dy)
        for (int dx = -ring; dx <= ring; ++dx)
          keys.push_back(cell_key(points_world[i] + cell_m_ * Eigen::Vector3d(dx, dy, dz)));
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

std::vector<int> FinalFaceIndex::faces_in_cells_around(const std::vector<Eigen::Vector3d>& points_world,
                                                       int ring) const {
  if (cells_.empty()) return {};
  return faces_in_keys(keys_around(points_world, ring));
}

}  // namespace seamesh
