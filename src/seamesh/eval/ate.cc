#include "seamesh/eval/ate.h"

#include <fmt/format.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

// Indices of `t` sorted by stamp (stable: duplicates keep file order).
std::vector<size_t> sorted_order(const Trajectory& t) {
  std::vector<size_t> idx(t.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::stable_sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return t[a].stamp_s < t[b].stamp_s; });
  return idx;
}

// evo's sync.matching_time_indices: for each stamp of `walk`, the nearest
// stamp of `other` (first one on ties, in sorted order), kept if within max_dt.
std::vector<std::pair<size_t, size_t>> match_nearest(const Trajectory& walk, const Trajectory& other,
                                                     double max_dt_s) {
  const auto wo = sorted_order(walk), oo = sorted_order(other);
  std::vector<double> os(oo.size());
  for (size_t k = 0; k < oo.size(); ++k) os[k] = other[oo[k]].stamp_s;
  std::vector<std::pair<size_t, size_t>> out;
  for (size_t wi : wo) {
    const double s = walk[wi].stamp_s;
    auto it = std::lower_bound(os.begin(), os.end(), s);
    size_t best = os.size();
    double best_d = INFINITY;
    // Candidates: the last element of the run before `it` (first of its run on
    // ties) and `it` itself; argmin takes the first minimum in sorted order.
    if (it != os.begin()) {
      auto prev = std::prev(it);
      auto first_of_run = std::lower_bound(os.begin(), os.end(), *prev);
      best = first_of_run - os.begin();
      best_d = std::abs(*prev - s);
    }
    if (it != os.end() && std::abs(*it - s) < best_d) {
      best = it - os.begin();
      best_d = std::abs(*it - s);
    }
    if (best < os.size() && best_d <= max_dt_s) out.emplace_back(wi, oo[best]);
  }
  return out;
}

}  // namespace

Alignment parse_alignment(const std::string& name) {
  if (name == "none") return Alignment::kNone;
  if (name == "se3") return Alignment::kSe3;
  if (name == "sim3") return Alignment::kSim3;
  throw Error(fmt::format("unknown alignment '{}' (expected none, se3 or sim3)", name));
}

std::vector<std::pair<size_t, size_t>> associate_by_time(const Trajectory& est, const Trajectory& ref,
                                                         double max_dt_s) {
  // evo_ape calls associate_trajectories(ref, est): it walks the second (est)
  // unless it is strictly longer than the first (ref).
  if (est.size() > ref.size()) {
    auto m = match_nearest(ref, est, max_dt_s);
    for (auto& p : m) std::swap(p.first, p.second);
    return m;
  }
  return match_nearest(est, ref, max_dt_s);
}

std::optional<Similarity> umeyama(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                                  bool with_scale) {
  const size_t n = src.size();
  if (n < 3 || dst.size() != n) return std::nullopt;
  Eigen::Vector3d mx = Eigen::Vector3d::Zero(), my = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    mx += src[i];
    my += dst[i];
  }
  mx /= (double)n;
  my /= (double)n;
  double sigma_x = 0;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d dx = src[i] - mx;
    sigma_x += dx.squaredNorm();
    cov += (dst[i] - my) * dx.transpose();
  }
  sigma_x /= (double)n;
  cov /= (double)n;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (svd.singularValues()(1) < 1e-15 || sigma_x < 1e-30) return std::nullopt;  // collinear or coincident
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) S(2, 2) = -1;  // no reflections
  Similarity out;
  out.R = svd.matrixU() * S * svd.matrixV().transpose();
  out.s = with_scale ? (svd.singularValues().asDiagonal() * S).trace() / sigma_x : 1.0;
  out.t = my - out.s * out.R * mx;
  return out;
}

ErrorStats compute_stats(std::vector<double> e) {
  ErrorStats s;
  s.count = e.size();
  if (e.empty()) return s;
  double sum = 0, sse = 0;
  for (double v : e) {
    sum += v;
    sse += v * v;
  }
  const double n = (double)e.size();
  s.mean = sum / n;
  s.sse = sse;
  s.rmse = std::sqrt(sse / n);
  double var = 0;
  for (double v : e) var += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(var / n);
  std::sort(e.begin(), e.end());
  s.min = e.front();
  s.max = e.back();
  const size_t m = e.size() / 2;
  s.median = e.size() % 2 ? e[m] : 0.5 * (e[m - 1] + e[m]);
  return s;
}

std::optional<Similarity> align_by_poses(const Trajectory& est, const Trajectory& ref,
                                         const std::vector<std::pair<size_t, size_t>>& pairs) {
  if (pairs.empty()) return std::nullopt;
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  Eigen::Vector3d me = Eigen::Vector3d::Zero(), mr = Eigen::Vector3d::Zero();
  for (auto [i, j] : pairs) {
    M += est[i].T_world_cam.linear() * ref[j].T_world_cam.linear().transpose();
    me += est[i].T_world_cam.translation();
    mr += ref[j].T_world_cam.translation();
  }
  Similarity S;
  S.R = orthonormalize(M);
  S.t = (me - S.R * mr) / (double)pairs.size();
  return S;
}

Trajectory crop_to_span(const Trajectory& ref, const std::vector<double>& stamps, double max_dt_s) {
  Trajectory out;
  if (stamps.empty()) return out;
  const auto [lo, hi] = std::minmax_element(stamps.begin(), stamps.end());
  for (const auto& p : ref)
    if (p.stamp_s >= *lo - max_dt_s && p.stamp_s <= *hi + max_dt_s) out.push_back(p);
  return out;
}

Trajectory apply_similarity(const Trajectory& traj, const Similarity& S) {
  Trajectory out = traj;
  for (auto& p : out) {
    p.T_world_cam.translation() = S.R * (S.s * p.T_world_cam.translation()) + S.t;
    p.T_world_cam.linear() = S.R * p.T_world_cam.linear();
  }
  return out;
}

namespace {

std::vector<std::pair<size_t, size_t>> pair_up(const Trajectory& est, const Trajectory& ref, bool by_index,
                                               double max_dt_s) {
  if (by_index) {
    if (est.size() != ref.size())
      throw Error(fmt::format("matching by index needs trajectories of the same length, got {} and {} poses",
                              est.size(), ref.size()));
    std::vector<std::pair<size_t, size_t>> m;
    for (size_t i = 0; i < est.size(); ++i) m.emplace_back(i, i);
    return m;
  }
  auto m = associate_by_time(est, ref, max_dt_s);
  if (m.size() < 3)
    throw Error(fmt::format("only {} poses match within {} s (of {} estimated, {} reference): no overlap in time; "
                            "check the files and --max-dt",
                            m.size(), max_dt_s, est.size(), ref.size()));
  return m;
}

}  // namespace

AteResult compute_ate(const Trajectory& est, const Trajectory& ref, const AteOptions& o) {
  AteResult r;
  r.pairs = pair_up(est, ref, o.match_by_index, o.max_dt_s);
  r.matched = r.pairs.size();
  std::vector<Eigen::Vector3d> src, dst;
  for (auto [i, j] : r.pairs) {
    src.push_back(est[i].T_world_cam.translation());
    dst.push_back(ref[j].T_world_cam.translation());
  }
  if (o.align != Alignment::kNone) {
    auto S = umeyama(src, dst, o.align == Alignment::kSim3);
    if (!S) throw Error("trajectory alignment failed: the matched positions are degenerate (collinear or identical)");
    r.alignment = *S;
  }
  for (size_t k = 0; k < src.size(); ++k) {
    const Eigen::Vector3d p = r.alignment.R * (r.alignment.s * src[k]) + r.alignment.t;
    r.errors.push_back((p - dst[k]).norm());
  }
  r.stats = compute_stats(r.errors);
  return r;
}

RpeResult compute_rpe(const Trajectory& est, const Trajectory& ref, const RpeOptions& o) {
  if (!(o.delta > 0)) throw Error("RPE delta must be > 0");
  const auto m = pair_up(est, ref, o.match_by_index, o.max_dt_s);
  std::vector<Pose> P, Q;
  for (auto [i, j] : m) {
    P.push_back(est[i].T_world_cam);
    Q.push_back(ref[j].T_world_cam);
  }
  std::vector<std::pair<size_t, size_t>> ids;
  if (o.delta_unit == "frames") {
    const size_t d = (size_t)std::llround(o.delta);
    if (d < 1 || std::abs(o.delta - (double)d) > 1e-9) throw Error("RPE delta in frames must be a positive integer");
    if (o.all_pairs) {
      for (size_t i = 0; i + d < P.size(); ++i) ids.emplace_back(i, i + d);
    } else {
      for (size_t i = 0; i + d < P.size(); i += d) ids.emplace_back(i, i + d);
    }
  } else if (o.delta_unit == "m") {
    // Path length along the reference, as evo's filter_pairs_by_path.
    if (o.all_pairs) {
      std::vector<double> dist(Q.size(), 0.0);
      for (size_t i = 1; i < Q.size(); ++i)
        dist[i] = dist[i - 1] + (Q[i].translation() - Q[i - 1].translation()).norm();
      const double tol = 0.1 * o.delta;
      for (size_t i = 0; i + 1 < Q.size(); ++i) {
        size_t best = i + 1;
        for (size_t j = i + 1; j < Q.size(); ++j)
          if (std::abs(dist[j] - dist[i] - o.delta) < std::abs(dist[best] - dist[i] - o.delta)) best = j;
        if (std::abs(dist[best] - dist[i] - o.delta) <= tol) ids.emplace_back(i, best);
      }
    } else {
      std::vector<size_t> keep;
      double path = 0;
      for (size_t i = 0; i < Q.size(); ++i) {
        if (i > 0) path += (Q[i].translation() - Q[i - 1].translation()).norm();
        if (path >= o.delta) {
          keep.push_back(i);
          path = 0;
        }
      }
      for (size_t k = 0; k + 1 < keep.size(); ++k) ids.emplace_back(keep[k], keep[k + 1]);
    }
  } else if (o.delta_unit == "s") {
    // Reference stamps are sorted by association; the nearest stamp to s_i + delta.
    std::vector<double> st;
    for (auto [i, j] : m) st.push_back(ref[j].stamp_s);
    const double tol = 0.05 * o.delta;
    for (size_t i = 0; i + 1 < st.size(); ++i) {
      const double want = st[i] + o.delta;
      size_t best = i + 1;
      for (size_t j = i + 1; j < st.size() && st[j] <= want + tol; ++j)
        if (std::abs(st[j] - want) < std::abs(st[best] - want)) best = j;
      if (std::abs(st[best] - want) <= tol) ids.emplace_back(i, best);
      if (!o.all_pairs && std::abs(st[best] - want) <= tol) {
        // Sliding start without all_pairs: the next pair starts where this one ended.
        i = best - 1;
      }
    }
  } else {
    throw Error(fmt::format("unknown RPE delta unit '{}' (expected frames, m or s)", o.delta_unit));
  }
  if (ids.empty()) throw Error("RPE: no pose pairs at that delta; use a smaller --delta");
  std::vector<double> et, er;
  for (auto [i, j] : ids) {
    const Pose E = (Q[i].inverse() * Q[j]).inverse() * (P[i].inverse() * P[j]);
    et.push_back(E.translation().norm());
    er.push_back(rotation_angle_rad(E.linear()) * 180.0 / M_PI);
  }
  RpeResult r;
  r.trans_m = compute_stats(et);
  r.rot_deg = compute_stats(er);
  r.pairs = ids.size();
  return r;
}

}  // namespace seamesh
