#include "seamesh/core/mesh_blocks.h"

#include <fmt/format.h>

#include <cmath>
#include <cstring>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

// FNV-1a over raw bytes.
void mix(uint64_t* h, const void* data, size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) {
    *h ^= p[i];
    *h *= 1099511628211ull;
  }
}

}  // namespace

MeshBlockDiff::MeshBlockDiff(double block_m, double quantum_m) : block_m_(block_m), quantum_m_(quantum_m) {
  if (!(block_m > 0.0) || !std::isfinite(block_m))
    throw Error(fmt::format("mesh block size {} m: must be positive and finite", block_m));
  if (!(quantum_m > 0.0) || !std::isfinite(quantum_m))
    throw Error(fmt::format("mesh block position quantum {} m: must be positive and finite", quantum_m));
}

MeshBlockDiff::Update MeshBlockDiff::update(const TexturedMesh& mesh) {
  const bool coloured = mesh.colors.size() == mesh.positions.size();
  std::map<Eigen::Vector3i, MeshBlock, CubeLess> blocks;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const Eigen::Vector3i& t = mesh.faces[f];
    Eigen::Vector3f c = Eigen::Vector3f::Zero();
    for (int k = 0; k < 3; ++k) {
      SEAMESH_CHECK(t[k] >= 0 && (size_t)t[k] < mesh.positions.size(), "mesh face index out of range");
      c += mesh.positions[t[k]];
    }
    c /= 3.f;
    const Eigen::Vector3i cube((int)std::floor(c.x() / block_m_), (int)std::floor(c.y() / block_m_),
                               (int)std::floor(c.z() / block_m_));
    MeshBlock& b = blocks[cube];
    if (b.faces.empty()) {
      b.cube = cube;
      b.hash = 1469598103934665603ull;
    }
    b.faces.push_back((int)f);
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f& p = mesh.positions[t[k]];
      const int64_t q[3] = {std::llround(p.x() / quantum_m_), std::llround(p.y() / quantum_m_),
                            std::llround(p.z() / quantum_m_)};
      mix(&b.hash, q, sizeof(q));
      if (coloured) mix(&b.hash, mesh.colors[t[k]].data(), 3);
    }
  }
  Update u;
  u.blocks = blocks.size();
  std::map<int, uint64_t> now;
  for (auto& [cube, b] : blocks) {
    auto [it, added] = ids_.emplace(cube, next_id_);
    if (added) ++next_id_;
    b.id = it->second;
    now[b.id] = b.hash;
    const auto old = published_.find(b.id);
    if (old == published_.end() || old->second != b.hash) u.changed.push_back(std::move(b));
  }
  for (const auto& [id, hash] : published_)
    if (!now.count(id)) u.removed.push_back(id);
  published_ = std::move(now);
  return u;
}

}  // namespace seamesh
