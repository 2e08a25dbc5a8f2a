#include "seamesh/mapping/final_face_index.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <tuple>

namespace seamesh {
namespace {

using Cell = std::tuple<long, long, long>;

Cell cell_of(const Eigen::Vector3d& p, double cell_m) {
  return {static_cast<long>(std::floor(p.x() / cell_m)), static_cast<long>(std::floor(p.y() / cell_m)),
          static_cast<long>(std::floor(p.z() / cell_m))};
}

TEST(FinalFaceIndex, ReturnsExactlyTheFacesInTheQueriedCellsAsBruteForce) {
  const double cell_m = 0.2;
  FinalFaceIndex index(cell_m);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  std::vector<Eigen::Vector3d> centroids;
  for (int id = 0; id < 2000; ++id) {
    centroids.emplace_back(u(rng), u(rng), u(rng));
    index.insert(id, centroids.back());
  }
  EXPECT_EQ(index.size(), 2000u);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Eigen::Vector3d> query;
    for (int k = 0; k < 40; ++k) query.emplace_back(u(rng), u(rng), u(rng));
    std::set<Cell> cells;
    for (const auto& q : query) cells.insert(cell_of(q, cell_m));
    std::vector<int> expected;
    for (int id = 0; id < 2000; ++id)
      if (cells.count(cell_of(centroids[id], cell_m))) expected.push_back(id);
    std::vector<int> got = index.faces_in_cells_of(query);
    const size_t n = got.size();
    std::sort(got.begin(), got.end());
    EXPECT_EQ(std::unique(got.begin(), got.end()), got.end()) << "a face listed twice";
    EXPECT_EQ(n, expected.size());
    EXPECT_EQ(got, expected);
  }
}

TEST(FinalFaceIndex, InsertsOnceAndMovesWithTheCentroid) {
  FinalFaceIndex index(0.5);
  EXPECT_TRUE(index.empty());
  EXPECT_TRUE(index.faces_in_cells_of({Eigen::Vector3d(0.1, 0.1, 0.1)}).empty());
  index.insert(3, Eigen::Vector3d(0.1, 0.1, 0.1));
  index.insert(3, Eigen::Vector3d(5.1, 0.1, 0.1));  // already listed: stays
  EXPECT_TRUE(index.contains(3));
  EXPECT_FALSE(index.contains(2));
  EXPECT_EQ(index.size(), 1u);
  EXPECT_EQ(index.faces_in_cells_of({Eigen::Vector3d(0.4, 0.2, 0.3)}), std::vector<int>{3});
  EXPECT_TRUE(index.faces_in_cells_of({Eigen::Vector3d(5.2, 0.2, 0.2)}).empty());
  // Moved within its voxel, then out of it.
  index.move(3, Eigen::Vector3d(0.4, 0.4, 0.4));
  EXPECT_EQ(index.faces_in_cells_of({Eigen::Vector3d(0.1, 0.1, 0.1)}), std::vector<int>{3});
  index.move(3, Eigen::Vector3d(-0.1, 0.1, 0.1));
  EXPECT_TRUE(index.faces_in_cells_of({Eigen::Vector3d(0.1, 0.1, 0.1)}).empty());
  EXPECT_EQ(index.faces_in_cells_of({Eigen::Vector3d(-0.4, 0.1, 0.1)}), std::vector<int>{3});
  // An unlisted face is not moved in.
  index.move(7, Eigen::Vector3d(0.1, 0.1, 0.1));
  EXPECT_FALSE(index.contains(7));
  EXPECT_TRUE(index.faces_in_cells_of({Eigen::Vector3d(0.1, 0.1, 0.1)}).empty());
  EXPECT_EQ(index.size(), 1u);
}

TEST(FinalFaceIndex, FacesComeVoxelByVoxelInKeyOrderAndListingOrder) {
  FinalFaceIndex index(1.0);
  const Eigen::Vector3d a(0.5, 0.5, 0.5), b(2.5, 0.5, 0.5);
  index.insert(4, b);
  index.insert(1, a);
  index.insert(0, b);
  index.insert(9, a);
  ASSERT_LT(index.cell_key(a), index.cell_key(b));
  // Repeated query points and query order do not matter.
  EXPECT_EQ(index.faces_in_cells_of({b, a, b, a}), (std::vector<int>{1, 9, 4, 0}));
}

TEST(FinalFaceIndex, KeysSeparateNeighbouringVoxelsOnEveryAxis) {
  FinalFaceIndex index(0.2);
  const Eigen::Vector3d p(0.1, -0.1, 0.3);
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d q = p;
    q[k] += 0.2;
    EXPECT_NE(index.cell_key(p), index.cell_key(q)) << "axis " << k;
    q = p;
    q[k] += 0.05;
    EXPECT_EQ(index.cell_key(p), index.cell_key(q)) << "axis " << k;
  }
}

TEST(FinalFaceIndex, EraseUnlistsAFaceAndKeepsTheOthersInOrder) {
  FinalFaceIndex index(1.0);
  const Eigen::Vector3d a(0.5, 0.5, 0.5);
  for (int id : {3, 7, 5}) index.insert(id, a);
  index.erase(7);
  index.erase(42);  // never listed: ignored
  EXPECT_FALSE(index.contains(7));
  EXPECT_EQ(index.size(), 2u);
  EXPECT_EQ(index.faces_in_cells_of({a}), (std::vector<int>{3, 5}));
  index.erase(3);
  index.erase(5);
  EXPECT_TRUE(index.empty());
  // Erased, it can be listed again.
  index.insert(7, a);
  EXPECT_EQ(index.faces_in_cells_of({a}), (std::vector<int>{7}));
}

TEST(FinalFaceIndex, TheCellsAroundAPointAreItsNeighbourVoxels) {
  FinalFaceIndex index(1.0);
  const Eigen::Vector3d c(0.5, 0.5, 0.5);
  int id = 0;
  for (int dz = -2; dz <= 2; ++dz)
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) index.insert(id++, c + Eigen::Vector3d(dx, dy, dz));
  EXPECT_EQ(index.faces_in_cells_around({c}, 0).size(), 1u);
  EXPECT_EQ(index.faces_in_cells_around({c}, 1).size(), 27u);
  EXPECT_EQ(index.faces_in_cells_around({c, c + Eigen::Vector3d(0.2, 0.1, 0)}, 2).size(), 125u);
  EXPECT_EQ(index.keys_around({c}, 1).size(), 27u);
}

}  // namespace
}  // namespace seamesh
