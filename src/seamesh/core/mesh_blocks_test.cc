#include "seamesh/core/mesh_blocks.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

// Two unit-sized triangles per 1 m cell along x: cells 0..n-1.
TexturedMesh strip(int n) {
  TexturedMesh m;
  for (int i = 0; i < n; ++i) {
    const int v = (int)m.positions.size();
    m.positions.push_back({i + 0.1f, 0.1f, 0.5f});
    m.positions.push_back({i + 0.9f, 0.1f, 0.5f});
    m.positions.push_back({i + 0.5f, 0.9f, 0.5f});
    m.positions.push_back({i + 0.9f, 0.9f, 0.5f});
    for (int k = 0; k < 4; ++k) m.colors.push_back({(uint8_t)(10 * i), 20, 30});
    m.faces.push_back({v, v + 1, v + 2});
    m.faces.push_back({v + 1, v + 3, v + 2});
  }
  return m;
}

TEST(MeshBlockDiff, FirstUpdateSendsEveryBlockThenOnlyWhatChanged) {
  MeshBlockDiff diff(1.0);
  TexturedMesh m = strip(4);
  MeshBlockDiff::Update u = diff.update(m);
  ASSERT_EQ(u.changed.size(), 4u);
  EXPECT_EQ(u.blocks, 4u);
  EXPECT_TRUE(u.removed.empty());
  size_t faces = 0;
  for (const auto& b : u.changed) {
    EXPECT_EQ(b.faces.size(), 2u);
    faces += b.faces.size();
    // Both faces of a block come from one cell.
    EXPECT_EQ(b.faces[0] / 2, b.faces[1] / 2);
    EXPECT_EQ(b.cube.x(), b.faces[0] / 2);
  }
  EXPECT_EQ(faces, m.faces.size());

  // The same mesh again (rebuilt, as build_mesh gives a new one): nothing to send.
  u = diff.update(strip(4));
  EXPECT_TRUE(u.changed.empty());
  EXPECT_TRUE(u.removed.empty());
  EXPECT_EQ(u.blocks, 4u);

  // A vertex of cell 2 moves, and a colour in cell 3 changes: those two blocks only.
  m = strip(4);
  m.positions[2 * 4 + 2].z() += 0.01f;
  m.colors[3 * 4 + 1][0] = 200;
  u = diff.update(m);
  ASSERT_EQ(u.changed.size(), 2u);
  std::vector<int> cells{u.changed[0].cube.x(), u.changed[1].cube.x()};
  std::sort(cells.begin(), cells.end());
  EXPECT_EQ(cells, (std::vector<int>{2, 3}));

  // A shift well under the 1 mm quantum (bundle adjustment's last digits): nothing.
  TexturedMesh nudged = m;
  for (auto& p : nudged.positions) p.x() += 1e-5f;
  EXPECT_TRUE(diff.update(nudged).changed.empty());
}

TEST(MeshBlockDiff, IdsAreStableAndEmptiedBlocksAreRemoved) {
  MeshBlockDiff diff(1.0);
  const MeshBlockDiff::Update first = diff.update(strip(3));
  std::map<int, int> id_of_cell;
  for (const auto& b : first.changed) id_of_cell[b.cube.x()] = b.id;
  ASSERT_EQ(id_of_cell.size(), 3u);

  // Cell 0 loses its faces (a merge removed them), a new cell 3 appears.
  TexturedMesh m = strip(4);
  m.faces.erase(m.faces.begin(), m.faces.begin() + 2);
  const MeshBlockDiff::Update u = diff.update(m);
  ASSERT_EQ(u.removed.size(), 1u);
  EXPECT_EQ(u.removed[0], id_of_cell[0]);
  ASSERT_EQ(u.changed.size(), 1u);
  EXPECT_EQ(u.changed[0].cube.x(), 3);
  EXPECT_EQ(id_of_cell.count(3), 0u);
  for (const auto& [cell, id] : id_of_cell) EXPECT_NE(u.changed[0].id, id);

  // Cell 0 comes back: its old id, sent again.
  const MeshBlockDiff::Update back = diff.update(strip(4));
  ASSERT_EQ(back.changed.size(), 1u);
  EXPECT_EQ(back.changed[0].id, id_of_cell[0]);
  EXPECT_TRUE(back.removed.empty());
}

TEST(MeshBlockDiff, BlockSizeMustBePositive) {
  EXPECT_THROW(MeshBlockDiff(0.0), Error);
  EXPECT_THROW(MeshBlockDiff(-1.0), Error);
  EXPECT_THROW(MeshBlockDiff(std::nan("")), Error);
}

}  // namespace
}  // namespace seamesh
