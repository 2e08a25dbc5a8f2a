#include "seamesh/mapping/surface_merge.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

// Inner sample points of a face, barycentric: the centroid and three points
// towards the corners. Points on edges are avoided: neighbours of one sheet
// touch there without overlapping.
constexpr double kSampleW[4][3] = {{1 / 3.0, 1 / 3.0, 1 / 3.0}, {0.7, 0.15, 0.15}, {0.15, 0.7, 0.15}, {0.15, 0.15, 0.7}};

struct Prepared {
  Eigen::Vector3d n;  // unit normal
  double area = 0;
  std::array<Eigen::Vector3d, 4> samples;
  Eigen::Vector3d lo, hi;  // bounding box
};

// Faces by the cells of a uniform grid that their (grown) bounding boxes touch.
class FaceGrid {
 public:
  FaceGrid(double cell_m, double grow_m) : cell_(cell_m), grow_(grow_m) {}
  void insert(int i, const Prepared& f) {
    for_cells(f, [&](int64_t key) { cells_[key].push_back(i); });
  }
  // Calls fn(j) once for each face j listed in the cells f touches; `mark`
  // (one entry per face, reset by the caller's stamp) deduplicates.
  template <class Fn>
  void near(const Prepared& f, std::vector<int>& mark, int stamp, const Fn& fn) const {
    for_cells(f, [&](int64_t key) {
      const auto it = cells_.find(key);
      if (it == cells_.end()) return;
      for (int j : it->second)
        if (mark[static_cast<size_t>(j)] != stamp) {
          mark[static_cast<size_t>(j)] = stamp;
          fn(j);
        }
    });
  }

 private:
  template <class Fn>
  void for_cells(const Prepared& f, const Fn& fn) const {
    Eigen::Vector3i a, b;
    for (int k = 0; k < 3; ++k) {
      a[k] = static_cast<int>(std::floor((f.lo[k] - grow_) / cell_));
      b[k] = static_cast<int>(std::floor((f.hi[k] + grow_) / cell_));
    }
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int x = a.x(); x <= b.x(); ++x)
          fn((static_cast<int64_t>(x) & 0x1FFFFF) | ((static_cast<int64_t>(y) & 0x1FFFFF) << 21) |
             ((static_cast<int64_t>(z) & 0x1FFFFF) << 42));
  }
  double cell_, grow_;
  std::unordered_map<int64_t, std::vector<int>> cells_;
};

bool shares_vertex(const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (a[i] == b[j]) return true;
  return false;
}

// Whether q lies within distance_m of face g's plane and inside g along its normal.
bool covers(const MergeFace& g, const Prepared& pg, const Eigen::Vector3d& q, double distance_m) {
  const double dist = pg.n.dot(q - g.p[0]);
  if (std::abs(dist) > distance_m) return false;
  const Eigen::Vector3d r = q - dist * pg.n;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d& a = g.p[k];
    const Eigen::Vector3d& b = g.p[(k + 1) % 3];
    if ((b - a).cross(r - a).dot(pg.n) < 0) return false;
  }
  return true;
}

}  // namespace

SurfaceMergePlan plan_surface_merge(const std::vector<MergeFace>& faces, const SurfaceMergeOptions& o) {
  SEAMESH_CHECK(o.distance_m > 0 && o.max_angle_deg > 0 && o.max_angle_deg < 90, "surface merge: bad options");
  SurfaceMergePlan plan;
  const int n = static_cast<int>(faces.size());
  if (n == 0) return plan;
  std::vector<Prepared> prep(static_cast<size_t>(n));
  std::vector<double> extents;
  extents.reserve(faces.size());
  for (int i = 0; i < n; ++i) {
    const MergeFace& f = faces[static_cast<size_t>(i)];
    Prepared& p = prep[static_cast<size_t>(i)];
    const Eigen::Vector3d c = (f.p[1] - f.p[0]).cross(f.p[2] - f.p[0]);
    p.area = 0.5 * c.norm();
    p.n = p.area > 0 ? Eigen::Vector3d(c / (2 * p.area)) : Eigen::Vector3d::Zero();
    for (int s = 0; s < 4; ++s) p.samples[s] = kSampleW[s][0] * f.p[0] + kSampleW[s][1] * f.p[1] + kSampleW[s][2] * f.p[2];
    p.lo = f.p[0].cwiseMin(f.p[1]).cwiseMin(f.p[2]);
    p.hi = f.p[0].cwiseMax(f.p[1]).cwiseMax(f.p[2]);
    extents.push_back((p.hi - p.lo).maxCoeff());
  }
  // Cells about a typical face: each face is listed in a few cells, and a
  // query sees the faces near it only.
  std::nth_element(extents.begin(), extents.begin() + n / 2, extents.end());
  const double cell = std::max({extents[static_cast<size_t>(n / 2)], o.distance_m, 1e-3});
  const double min_cos = std::cos(o.max_angle_deg * M_PI / 180.0);
  const auto compatible = [&](int i, int j) {
    const MergeFace &a = faces[static_cast<size_t>(i)], &b = faces[static_cast<size_t>(j)];
    const Prepared &pa = prep[static_cast<size_t>(i)], &pb = prep[static_cast<size_t>(j)];
    return pa.area > 0 && pb.area > 0 && std::abs(a.created_seq - b.created_seq) > o.min_seq_gap &&
           std::abs(pa.n.dot(pb.n)) >= min_cos && !shares_vertex(a.v, b.v);
  };
  const auto covers_sample = [&](int g, const Eigen::Vector3d& q) {
    return covers(faces[static_cast<size_t>(g)], prep[static_cast<size_t>(g)], q, o.distance_m);
  };

  // 1. Faces with a copy.
  FaceGrid grid(cell, o.distance_m);
  for (int i = 0; i < n; ++i)
    if (prep[static_cast<size_t>(i)].area > 0) grid.insert(i, prep[static_cast<size_t>(i)]);
  std::vector<int> mark(static_cast<size_t>(n), -1);
  std::vector<char> dup(static_cast<size_t>(n), 0);
  for (int i = 0; i < n; ++i) {
    if (dup[static_cast<size_t>(i)] || prep[static_cast<size_t>(i)].area <= 0) continue;
    grid.near(prep[static_cast<size_t>(i)], mark, i, [&](int j) {
      if (dup[static_cast<size_t>(i)] || !compatible(i, j)) return;
      bool overlap = false;
      for (const Eigen::Vector3d& q : prep[static_cast<size_t>(i)].samples) overlap = overlap || covers_sample(j, q);
      for (const Eigen::Vector3d& q : prep[static_cast<size_t>(j)].samples) overlap = overlap || covers_sample(i, q);
      if (overlap) dup[static_cast<size_t>(i)] = dup[static_cast<size_t>(j)] = 1;
    });
  }

  // 2. Sheets: the faces with a copy, by the pass that made them (slices of
  // min_seq_gap frames). Not by connectivity: where the drift grew
  // gradually, a later pass is joined to the earlier one through the faces
  // between them, and a sheet could not cover itself.
  for (int i = 0; i < n; ++i) plan.duplicated += dup[static_cast<size_t>(i)];
  if (plan.duplicated == 0) return plan;
  struct Sheet {
    double score_area = 0, area = 0;
    int oldest = 0;
    std::vector<int> faces;
  };
  const int slice = std::max(1, o.min_seq_gap);
  std::unordered_map<int, Sheet> sheets;
  for (int i = 0; i < n; ++i) {
    if (!dup[static_cast<size_t>(i)]) continue;
    const int seq = faces[static_cast<size_t>(i)].created_seq;
    Sheet& s = sheets[seq >= 0 ? seq / slice : -1 - (-1 - seq) / slice];
    if (s.faces.empty()) s.oldest = seq;
    s.faces.push_back(i);
    s.area += prep[static_cast<size_t>(i)].area;
    s.score_area += prep[static_cast<size_t>(i)].area * faces[static_cast<size_t>(i)].texture_score;
    s.oldest = std::min(s.oldest, seq);
  }
  std::vector<std::pair<int, const Sheet*>> order;
  for (const auto& [root, s] : sheets) order.push_back({root, &s});
  std::sort(order.begin(), order.end(), [&o](const auto& a, const auto& b) {
    if (o.keep_older && a.second->oldest != b.second->oldest) return a.second->oldest < b.second->oldest;
    const double sa = a.second->area > 0 ? a.second->score_area / a.second->area : 0;
    const double sb = b.second->area > 0 ? b.second->score_area / b.second->area : 0;
    if (sa != sb) return sa > sb;
    return a.second->oldest != b.second->oldest ? a.second->oldest < b.second->oldest : a.first < b.first;
  });

  // 3. Best sheet first: a face covered by kept faces of better sheets goes.
  FaceGrid kept(cell, o.distance_m);
  std::vector<char> removed(static_cast<size_t>(n), 0), seam(static_cast<size_t>(n), 0);
  std::fill(mark.begin(), mark.end(), -1);
  int stamp = 0;
  for (const auto& [root, sheet] : order) {
    std::vector<int> keep;
    for (int i : sheet->faces) {
      const Prepared& p = prep[static_cast<size_t>(i)];
      std::vector<int> coverers;
      std::array<bool, 4> hit{false, false, false, false};
      kept.near(p, mark, stamp++, [&](int j) {
        if (!compatible(i, j)) return;
        bool any = false;
        for (int s = 0; s < 4; ++s)
          if (!hit[s] && covers_sample(j, p.samples[s])) hit[s] = any = true;
        if (any) coverers.push_back(j);
      });
      if (hit[0] && hit[1] && hit[2] && hit[3]) {
        removed[static_cast<size_t>(i)] = 1;
        for (int j : coverers) seam[static_cast<size_t>(j)] = 1;
      } else {
        keep.push_back(i);
      }
    }
    for (int i : keep) kept.insert(i, prep[static_cast<size_t>(i)]);
  }

  // 4. Kept neighbours of removed faces are at the seam too.
  std::unordered_map<int, char> removed_vertex;
  for (int i = 0; i < n; ++i)
    if (removed[static_cast<size_t>(i)])
      for (int k = 0; k < 3; ++k) removed_vertex[faces[static_cast<size_t>(i)].v[k]] = 1;
  for (int i = 0; i < n; ++i) {
    if (removed[static_cast<size_t>(i)]) continue;
    for (int k = 0; k < 3; ++k)
      if (removed_vertex.count(faces[static_cast<size_t>(i)].v[k])) seam[static_cast<size_t>(i)] = 1;
  }
  for (int i = 0; i < n; ++i) {
    if (removed[static_cast<size_t>(i)]) plan.remove.push_back(faces[static_cast<size_t>(i)].id);
    else if (seam[static_cast<size_t>(i)]) plan.seam.push_back(faces[static_cast<size_t>(i)].id);
  }
  std::sort(plan.remove.begin(), plan.remove.end());
  std::sort(plan.seam.begin(), plan.seam.end());
  return plan;
}

}  // namespace seamesh
