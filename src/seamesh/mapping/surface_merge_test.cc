#include "seamesh/mapping/surface_merge.h"

#include <gtest/gtest.h>

#include <set>

namespace seamesh {
namespace {

// A sheet of 2 x nx x ny triangles on the plane z = z0 + slope_x * x over
// [x0, x0 + nx h] x [0, ny h], its vertex ids from `first_vertex`, made at
// frame `seq`, with one texture score.
std::vector<MergeFace> sheet(double x0, int nx, int ny, double h, double z0, int seq, double score, int first_vertex,
                             int first_id, double slope_x = 0.0) {
  std::vector<MergeFace> out;
  const auto vid = [&](int i, int j) { return first_vertex + j * (nx + 1) + i; };
  const auto pos = [&](int i, int j) {
    const double x = x0 + i * h;
    return Eigen::Vector3d(x, j * h, z0 + slope_x * x);
  };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      for (int t = 0; t < 2; ++t) {
        MergeFace f;
        f.id = first_id + static_cast<int>(out.size());
        const std::array<std::pair<int, int>, 3> c =
            t == 0 ? std::array<std::pair<int, int>, 3>{{{i, j}, {i + 1, j}, {i + 1, j + 1}}}
                   : std::array<std::pair<int, int>, 3>{{{i, j}, {i + 1, j + 1}, {i, j + 1}}};
        for (int k = 0; k < 3; ++k) {
          f.v[k] = vid(c[k].first, c[k].second);
          f.p[k] = pos(c[k].first, c[k].second);
        }
        f.created_seq = seq;
        f.texture_score = score;
        out.push_back(f);
      }
  return out;
}

std::vector<MergeFace> join(std::vector<MergeFace> a, const std::vector<MergeFace>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

TEST(SurfaceMerge, TheWorseTexturedCopyIsRemovedWhereTheOtherCoversIt) {
  // Old sheet over x in [0, 1], a newer one 2 cm above over x in [0.5, 1.5],
  // offset by a third of a cell so the grids do not line up.
  const std::vector<MergeFace> old_sheet = sheet(0.0, 20, 10, 0.05, 1.0, 0, 400.0, 0, 0);
  const std::vector<MergeFace> new_sheet = sheet(0.5167, 20, 10, 0.05, 1.02, 500, 300.0, 10000, 1000);
  SurfaceMergeOptions o;
  const SurfaceMergePlan plan = plan_surface_merge(join(old_sheet, new_sheet), o);
  ASSERT_FALSE(plan.remove.empty());
  // Only faces of the worse (new) sheet go, and only those inside the old one's span.
  for (int id : plan.remove) {
    ASSERT_GE(id, 1000);
    const MergeFace& f = new_sheet[static_cast<size_t>(id - 1000)];
    for (const auto& p : f.p) EXPECT_LE(p.x(), 1.0 + 1e-9);
  }
  // Every new face whole inside the old sheet's span is removed: nothing
  // stays doubled there.
  std::set<int> removed(plan.remove.begin(), plan.remove.end());
  int inside = 0;
  for (const MergeFace& f : new_sheet) {
    bool in = true;
    for (const auto& p : f.p) in = in && p.x() <= 1.0 + 1e-9;
    if (!in) continue;
    ++inside;
    EXPECT_TRUE(removed.count(f.id)) << "face " << f.id << " stays doubled";
  }
  EXPECT_GT(inside, 100);
  EXPECT_EQ(static_cast<int>(plan.remove.size()), inside);
  // The seam: kept faces of both sheets; none removed.
  ASSERT_FALSE(plan.seam.empty());
  for (int id : plan.seam) EXPECT_FALSE(removed.count(id));
  EXPECT_GT(plan.duplicated, static_cast<int>(plan.remove.size()));
}

TEST(SurfaceMerge, TheBetterTexturedCopyIsKeptWhicheverIsOlder) {
  const std::vector<MergeFace> old_sheet = sheet(0.0, 10, 10, 0.05, 1.0, 0, 100.0, 0, 0);
  const std::vector<MergeFace> new_sheet = sheet(0.0167, 10, 10, 0.05, 0.98, 500, 300.0, 10000, 1000);
  const SurfaceMergePlan plan = plan_surface_merge(join(old_sheet, new_sheet), SurfaceMergeOptions{});
  ASSERT_FALSE(plan.remove.empty());
  for (int id : plan.remove) EXPECT_LT(id, 1000) << "the better (newer) copy lost a face";
  // Keeping the older copy instead.
  SurfaceMergeOptions older;
  older.keep_older = true;
  const SurfaceMergePlan kept_old = plan_surface_merge(join(old_sheet, new_sheet), older);
  ASSERT_FALSE(kept_old.remove.empty());
  for (int id : kept_old.remove) EXPECT_GE(id, 1000) << "the older copy lost a face";
}

// A pass that drifted gradually is one connected mesh with the pass it
// overlaps (faces between them share vertices): the copies are still told
// apart, by the time they were made.
TEST(SurfaceMerge, CopiesJoinedThroughTheMeshAreStillMerged) {
  const std::vector<MergeFace> old_sheet = sheet(0.0, 10, 10, 0.05, 1.0, 0, 300.0, 0, 0);
  // Its vertex ids start at the old sheet's last one: the two share a vertex.
  const std::vector<MergeFace> new_sheet = sheet(0.0167, 10, 10, 0.05, 1.02, 500, 100.0, 120, 1000);
  const SurfaceMergePlan plan = plan_surface_merge(join(old_sheet, new_sheet), SurfaceMergeOptions{});
  EXPECT_GT(plan.remove.size(), 150u);
  for (int id : plan.remove) EXPECT_GE(id, 1000);
}

TEST(SurfaceMerge, SurfacesThatAreNotCopiesStay) {
  const SurfaceMergeOptions o;  // 5 cm, 30 degrees, 25 frames
  const std::vector<MergeFace> a = sheet(0.0, 10, 10, 0.05, 1.0, 0, 100.0, 0, 0);
  // Too far apart along the normal.
  EXPECT_TRUE(plan_surface_merge(join(a, sheet(0.01, 10, 10, 0.05, 1.08, 500, 50.0, 10000, 1000)), o).remove.empty());
  // Made within one window (the mapper's own eq. 4 keeps those apart).
  EXPECT_TRUE(plan_surface_merge(join(a, sheet(0.01, 10, 10, 0.05, 1.02, 20, 50.0, 10000, 1000)), o).remove.empty());
  // At 45 degrees to it, crossing it.
  EXPECT_TRUE(
      plan_surface_merge(join(a, sheet(0.01, 10, 10, 0.05, 0.75, 500, 50.0, 10000, 1000, 1.0)), o).remove.empty());
  // Side by side, not overlapping.
  const SurfaceMergePlan side = plan_surface_merge(join(a, sheet(0.5, 10, 10, 0.05, 1.0, 500, 50.0, 10000, 1000)), o);
  EXPECT_TRUE(side.remove.empty());
  EXPECT_EQ(side.duplicated, 0);
  // One sheet alone, and nothing.
  EXPECT_TRUE(plan_surface_merge(a, o).remove.empty());
  EXPECT_TRUE(plan_surface_merge({}, o).remove.empty());
}

TEST(SurfaceMerge, AThirdCopyIsRemovedToo) {
  std::vector<MergeFace> all = sheet(0.0, 10, 10, 0.05, 1.0, 0, 300.0, 0, 0);
  all = join(all, sheet(0.0167, 10, 10, 0.05, 1.02, 500, 200.0, 10000, 1000));
  all = join(all, sheet(0.0333, 10, 10, 0.05, 0.98, 1000, 100.0, 20000, 2000));
  const SurfaceMergePlan plan = plan_surface_merge(all, SurfaceMergeOptions{});
  int second = 0, third = 0;
  for (int id : plan.remove) {
    EXPECT_GE(id, 1000);
    second += id >= 1000 && id < 2000;
    third += id >= 2000;
  }
  EXPECT_GT(second, 100);
  EXPECT_GT(third, 100);
}

}  // namespace
}  // namespace seamesh
