#include "seamesh/tracking/matcher.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "seamesh/tracking/chi2.h"

namespace seamesh::tracking {
namespace {

constexpr int kHistBins = 30;

// Keeps the matches whose rotation difference falls in the three most
// populated bins of the histogram; returns the indices to reject.
class RotationHistogram {
 public:
  void add(float angle_diff_deg, int idx) {
    float a = angle_diff_deg;
    if (a < 0) a += 360.f;
    int b = static_cast<int>(std::lround(a * kHistBins / 360.f)) % kHistBins;
    bins_[b].push_back(idx);
  }
  std::vector<int> rejected() const {
    int m1 = -1, m2 = -1, m3 = -1;
    size_t s1 = 0, s2 = 0, s3 = 0;
    for (int i = 0; i < kHistBins; ++i) {
      const size_t s = bins_[i].size();
      if (s > s1) {
        s3 = s2; m3 = m2; s2 = s1; m2 = m1; s1 = s; m1 = i;
      } else if (s > s2) {
        s3 = s2; m3 = m2; s2 = s; m2 = i;
      } else if (s > s3) {
        s3 = s; m3 = i;
      }
    }
    // Secondary bins only count when they are not much smaller than the first.
    if (s2 < 0.1 * s1) m2 = -1;
    if (s3 < 0.1 * s1) m3 = -1;
    std::vector<int> out;
    for (int i = 0; i < kHistBins; ++i)
      if (i != m1 && i != m2 && i != m3) out.insert(out.end(), bins_[i].begin(), bins_[i].end());
    return out;
  }

 private:
  std::array<std::vector<int>, kHistBins> bins_;
};

}  // namespace

int search_from_last_frame(Frame& cur, const Frame& last, double th) {
  int n = 0;
  RotationHistogram hist;
  const auto& pyr = cur.cam->pyramid;
  std::vector<int> cand;
  for (size_t i = 0; i < last.size(); ++i) {
    const MapPointPtr& mp = last.points[i];
    if (!mp || mp->bad || last.outlier[i]) continue;
    Eigen::Vector2d px;
    double ur, z;
    if (!cur.project(mp->p_world, px, ur, z)) continue;
    const int lvl = last.features.octave[i];
    const double r = th * pyr.scale[lvl];
    cur.grid.in_area(px.x(), px.y(), r, std::max(0, lvl - 1), lvl + 1, cand);
    const uchar* d = mp->descriptor.empty() ? last.features.descriptors.ptr<uchar>(i) : mp->descriptor.ptr<uchar>();
    int best = 256, best_idx = -1;
    for (int j : cand) {
      if (cur.points[j] && cur.points[j]->observations.size() > 0) continue;
      if (cur.features.depth_m[j] > 0 && std::abs(ur - cur.features.u_right[j]) > r) continue;
      const int dist = hamming(d, cur.features.descriptors.ptr<uchar>(j));
      if (dist < best) {
        best = dist;
        best_idx = j;
      }
    }
    if (best_idx >= 0 && best <= kHammingHigh) {
      cur.points[best_idx] = mp;
      cur.outlier[best_idx] = 0;
      hist.add(last.features.angle_deg[i] - cur.features.angle_deg[best_idx], best_idx);
      ++n;
    }
  }
  for (int j : hist.rejected()) {
    cur.points[j] = nullptr;
    --n;
  }
  return n;
}

int search_local_points(Frame& cur, const std::vector<MapPointPtr>& points, double th, bool count_visible) {
  int n = 0;
  const auto& pyr = cur.cam->pyramid;
  const Eigen::Vector3d center = cur.camera_center();
  std::vector<int> cand;
  for (const MapPointPtr& mp : points) {
    if (!mp || mp->bad || mp->descriptor.empty() || mp->last_seen_frame == cur.id) continue;
    Eigen::Vector2d px;
    double ur, z;
    if (!cur.project(mp->p_world, px, ur, z)) continue;
    const Eigen::Vector3d v = mp->p_world - center;
    const double dist = v.norm();
    if (dist < 0.8 * mp->min_distance || dist > 1.2 * mp->max_distance) continue;
    const double cos_view = v.dot(mp->normal) / dist;
    if (cos_view < 0.5) continue;
    if (count_visible) ++mp->n_visible;
    const int lvl = mp->predict_level(dist, pyr);
    const double r = th * (cos_view > 0.998 ? 2.5 : 4.0) * pyr.scale[lvl];
    cur.grid.in_area(px.x(), px.y(), r, lvl - 1, lvl, cand);
    const uchar* d = mp->descriptor.ptr<uchar>();
    int best = 256, best2 = 256, best_lvl = -1, best_lvl2 = -1, best_idx = -1;
    for (int j : cand) {
      if (cur.points[j] && !cur.points[j]->observations.empty()) continue;
      if (cur.features.depth_m[j] > 0 && std::abs(ur - cur.features.u_right[j]) > r) continue;
      const int dd = hamming(d, cur.features.descriptors.ptr<uchar>(j));
      if (dd < best) {
        best2 = best;
        best_lvl2 = best_lvl;
        best = dd;
        best_lvl = cur.features.octave[j];
        best_idx = j;
      } else if (dd < best2) {
        best2 = dd;
        best_lvl2 = cur.features.octave[j];
      }
    }
    if (best_idx < 0 || best > kHammingHigh) continue;
    if (best_lvl == best_lvl2 && best > 0.8 * best2) continue;
    cur.points[best_idx] = mp;
    cur.outlier[best_idx] = 0;
    ++n;
  }
  return n;
}

int search_keyframe(const KeyFrame& kf, Frame& cur) {
  int n = 0;
  RotationHistogram hist;
  std::vector<int> taken(cur.size(), -1);
  for (size_t i = 0; i < kf.points.size(); ++i) {
    const MapPointPtr& mp = kf.points[i];
    if (!mp || mp->bad) continue;
    const uchar* d = kf.features.descriptors.ptr<uchar>(i);
    int best = 256, best2 = 256, best_idx = -1;
    for (size_t j = 0; j < cur.size(); ++j) {
      const int dd = hamming(d, cur.features.descriptors.ptr<uchar>(j));
      if (dd < best) {
        best2 = best;
        best = dd;
        best_idx = static_cast<int>(j);
      } else if (dd < best2) {
        best2 = dd;
      }
    }
    if (best_idx < 0 || best > kHammingLow || best > 0.7 * best2) continue;
    if (cur.points[best_idx] || taken[best_idx] >= 0) continue;
    taken[best_idx] = static_cast<int>(i);
    cur.points[best_idx] = mp;
    cur.outlier[best_idx] = 0;
    hist.add(kf.features.angle_deg[i] - cur.features.angle_deg[best_idx], best_idx);
    ++n;
  }
  for (int j : hist.rejected()) {
    cur.points[j] = nullptr;
    --n;
  }
  return n;
}

int fuse_points(Map& map, KeyFrame* kf, const std::vector<MapPointPtr>& points, double th) {
  int n = 0;
  const auto& pyr = kf->cam->pyramid;
  const Eigen::Vector3d center = kf->camera_center();
  std::vector<int> cand;
  for (const MapPointPtr& mp0 : points) {
    const MapPoint* mp = mp0.get();
    if (!mp || mp->bad) continue;
    // The geometric gates first: most points fail them, and they read the
    // point itself, where the observation lookup walks a tree.
    Eigen::Vector2d px;
    double ur, z;
    if (!kf->project(mp->p_world, px, ur, z)) continue;
    const Eigen::Vector3d v = mp->p_world - center;
    const double dist = v.norm();
    if (dist < 0.8 * mp->min_distance || dist > 1.2 * mp->max_distance) continue;
    if (v.dot(mp->normal) < 0.5 * dist) continue;
    if (mp->descriptor.empty() || mp->observations.count(kf)) continue;
    const int lvl = mp->predict_level(dist, pyr);
    const double r = th * pyr.scale[lvl];
    kf->grid.in_area(px.x(), px.y(), r, lvl - 1, lvl, cand);
    int best = 256, best_idx = -1;
    for (int j : cand) {
      const int kl = kf->features.octave[j];
      // Reprojection gate: the 95 % chi2 bound of the observation's kind.
      const double inv_s2 = pyr.inv_sigma2[kl];
      const double eu = px.x() - kf->features.px[j].x(), ev = px.y() - kf->features.px[j].y();
      double e2 = (eu * eu + ev * ev) * inv_s2;
      if (kf->features.depth_m[j] > 0) {
        const double er = ur - kf->features.u_right[j];
        if (e2 + er * er * inv_s2 > kChi2Stereo95) continue;
      } else if (e2 > kChi2Mono95) {
        continue;
      }
      const int dd = hamming(mp->descriptor.ptr<uchar>(), kf->features.descriptors.ptr<uchar>(j));
      if (dd < best) {
        best = dd;
        best_idx = j;
      }
    }
    if (best_idx < 0 || best > kHammingLow) continue;
    const MapPointPtr keep = mp0;  // replace_point may drop the caller's last reference
    MapPointPtr existing = kf->points[best_idx];
    if (existing && !existing->bad) {
      if (existing->observations.size() > keep->observations.size()) map.replace_point(keep, existing);
      else map.replace_point(existing, keep);
    } else {
      Map::add_observation(keep, kf, best_idx);
    }
    ++n;
  }
  return n;
}

std::vector<std::pair<int, int>> search_for_triangulation(const KeyFrame& kf1, const KeyFrame& kf2) {
  // Fundamental matrix between the undistorted images: F12 = K^-T [t12]x R12 K^-1.
  const Pose T12 = kf1.T_cam_world() * kf2.T_cam_world().inverse();
  const Eigen::Matrix3d R = T12.linear();
  const Eigen::Vector3d t = T12.translation();
  Eigen::Matrix3d tx;
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  const Eigen::Matrix3d Kinv = kf1.cam->camera.K().inverse();
  const Eigen::Matrix3d F12 = Kinv.transpose() * tx * R * Kinv;
  // Epipole of kf1 in kf2: matches near it are unreliable (low parallax).
  const Eigen::Vector3d c1_in_2 = kf2.T_cam_world() * kf1.camera_center();
  Eigen::Vector2d ep(-1e9, -1e9);
  if (c1_in_2.z() > 1e-6) ep = kf2.cam->camera.project_undistorted(c1_in_2);
  const auto& pyr = kf1.cam->pyramid;
  // kf2's keypoints without a map point that are not near the epipole
  // (matches there are unreliable: low parallax), with the epipolar band of
  // each (3.84 sigma^2 of its level). Both gates are cheaper than a
  // descriptor distance, so they come first; the matches are the same as
  // with the distance first, since every gate only skips a candidate.
  struct Candidate {
    double x, y, band;
    int j;
  };
  std::vector<Candidate> free2;
  for (size_t j = 0; j < kf2.points.size(); ++j) {
    if (kf2.points[j]) continue;
    const double s2 = pyr.scale[kf2.features.octave[j]];
    const Eigen::Vector2d& p2 = kf2.features.px[j];
    if ((p2 - ep).squaredNorm() < 100 * s2) continue;
    free2.push_back({p2.x(), p2.y(), 3.84 * s2 * s2, static_cast<int>(j)});
  }
  std::vector<std::pair<int, int>> out;
  std::vector<int> taken(kf2.points.size(), -1);
  for (size_t i = 0; i < kf1.points.size(); ++i) {
    if (kf1.points[i]) continue;
    const uchar* d1 = kf1.features.descriptors.ptr<uchar>(i);
    const Eigen::Vector3d x1(kf1.features.px[i].x(), kf1.features.px[i].y(), 1.0);
    const Eigen::Vector3d line = x1.transpose() * F12;  // epipolar line in kf2: l = F12^T x1
    const double ln = line.head<2>().squaredNorm();
    if (ln < 1e-12) continue;
    int best = 256, best2 = 256, best_j = -1;
    for (const Candidate& c : free2) {
      const double num = line.x() * c.x + line.y() * c.y + line.z();
      if (num * num / ln >= c.band) continue;
      const int dd = hamming(d1, kf2.features.descriptors.ptr<uchar>(c.j));
      if (dd >= best2) continue;
      if (dd < best) {
        best2 = best;
        best = dd;
        best_j = c.j;
      } else {
        best2 = dd;
      }
    }
    if (best_j < 0 || best > kHammingLow || (best2 < 256 && best > 0.9 * best2)) continue;
    if (taken[best_j] >= 0) continue;
    taken[best_j] = static_cast<int>(i);
    out.emplace_back(static_cast<int>(i), best_j);
  }
  return out;
}

}  // namespace seamesh::tracking
