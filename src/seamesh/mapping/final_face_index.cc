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

std::vector<int> FinalFaceIndex::faces_in_cells_of(const std::vector<Eigen::Vector3d>& points_world) const {
  std::vector<int> out;
  if (cells_.empty()) return out;
  std::vector<uint64_t> keys;
  keys.reserve(points_world.size());
  for (const Eigen::Vector3d& p : points_world) keys.push_back(cell_key(p));
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  for (uint64_t key : keys) {
    const auto it = cells_.find(key);
    if (it != cells_.end()) out.insert(out.end(), it->second.begin(), it->second.end());
  }
  return out;
}

}  // namespace seamesh
