#pragma once
// A mesh published in blocks, so that a viewer receives only what changed:
// faces are grouped by the cube (side block_m) that holds their centroid,
// and each publication is compared with the one before, block by block, by
// a hash of the block's vertex positions (rounded to quantum_m, so that a
// sub-millimetre shift after bundle adjustment does not resend a block) and
// colours. This is how the ROS node sends the mesh to RViz as it grows (a
// marker per block).
#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <vector>

#include "seamesh/core/mesh.h"

namespace seamesh {

struct MeshBlock {
  int id = 0;                 // stable for the block's cube across updates
  Eigen::Vector3i cube;       // floor(centroid / block_m)
  std::vector<int> faces;     // indices into the mesh given to update()
  uint64_t hash = 0;          // of the faces' rounded corner positions and colours, in order
};

class MeshBlockDiff {
 public:
  // Throws Error when block_m or quantum_m is not positive and finite.
  explicit MeshBlockDiff(double block_m, double quantum_m = 0.001);

  struct Update {
    std::vector<MeshBlock> changed;  // new blocks, and blocks whose faces changed
    std::vector<int> removed;        // ids of blocks that hold no face any more
    size_t blocks = 0;               // blocks of the mesh, changed or not
  };
  // The blocks of `mesh` that differ from the previous call's (all of them
  // on the first call). Faces with an index outside the mesh are an
  // internal error.
  Update update(const TexturedMesh& mesh);

  double block_m() const { return block_m_; }

 private:
  struct CubeLess {
    bool operator()(const Eigen::Vector3i& a, const Eigen::Vector3i& b) const {
      return a.x() != b.x() ? a.x() < b.x() : a.y() != b.y() ? a.y() < b.y() : a.z() < b.z();
    }
  };
  double block_m_, quantum_m_;
  int next_id_ = 0;
  std::map<Eigen::Vector3i, int, CubeLess> ids_;          // every cube ever seen
  std::map<int, uint64_t> published_;                     // id -> hash, blocks now published
};

}  // namespace seamesh
