#include "seamesh/tracking/local_mapping.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <set>

#include "seamesh/core/error.h"
#include "seamesh/core/thread_priority.h"
#include "seamesh/core/timer.h"
#include "seamesh/tracking/chi2.h"
#include "seamesh/tracking/matcher.h"

namespace seamesh::tracking {

void LocalMappingStats::add(const LocalMappingStats& o) {
  culled_points += o.culled_points;
  new_points += o.new_points;
  fused += o.fused;
  culled_keyframes += o.culled_keyframes;
  prepare_ms += o.prepare_ms;
  cull_ms += o.cull_ms;
  triangulate_ms += o.triangulate_ms;
  fuse_ms += o.fuse_ms;
  ba_ms += o.ba_ms;
  kf_cull_ms += o.kf_cull_ms;
  total_ms += o.total_ms;
  ba.observations += o.ba.observations;
  ba.points += o.ba.points;
  ba.local_keyframes += o.ba.local_keyframes;
  ba.fixed_keyframes += o.ba.fixed_keyframes;
  ba.outliers_removed += o.ba.outliers_removed;
  ba.iterations += o.ba.iterations;
  ba.solve_ms += o.ba.solve_ms;
  ba.setup_ms += o.ba.setup_ms;
  ba.evaluate_ms += o.ba.evaluate_ms;
  ba.linear_ms += o.ba.linear_ms;
  ++ba_runs;
}

LocalMappingStats LocalMapper::totals() const {
  std::lock_guard<std::mutex> lock(totals_mutex_);
  return totals_;
}

LocalMapper::LocalMapper(Map& map, const LocalMappingOptions& options) : map_(map), options_(options) {
  options_.check();
}

LocalMapper::~LocalMapper() { stop(); }

LocalMappingStats LocalMapper::process(KeyFrame* kf) {
  Stopwatch sw;
  LocalMappingStats st;
  abort_ba_ = false;
  size_t keyframes = 0;  // read on the lock: the tracker adds keyframes meanwhile
  {
    std::lock_guard<std::mutex> lock(map_.mutex);
    keyframes = map_.num_keyframes();
    // The tracker added kf's observations; points born in kf are "recent".
    for (const MapPointPtr& mp : kf->points) {
      if (!mp || mp->bad) continue;
      if (mp->first_kf_id == kf->id) recent_.push_back(mp);
      mp->update_normal_and_depth();
      mp->update_descriptor();
    }
    Map::update_connections(kf);
    st.prepare_ms = sw.elapsed_ms();
    Stopwatch s1;
    cull_recent_points(kf, st);
    st.cull_ms = s1.elapsed_ms();
    Stopwatch s2;
    triangulate(kf, st);
    st.triangulate_ms = s2.elapsed_ms();
    Stopwatch s3;
    fuse(kf, st);
    st.fuse_ms = s3.elapsed_ms();
  }
  Stopwatch s4;
  if (keyframes > 2 && options_.ba.iterations_robust + options_.ba.iterations_refine > 0)
    st.ba = local_bundle_adjustment(kf, map_, options_.ba, &abort_ba_);
  st.ba_ms = s4.elapsed_ms();
  {
    Stopwatch s5;
    std::lock_guard<std::mutex> lock(map_.mutex);
    if (options_.cull_keyframes) cull_keyframes(kf, st);
    st.kf_cull_ms = s5.elapsed_ms();
  }
  st.total_ms = sw.elapsed_ms();
  total_ms_ = total_ms_ + st.total_ms;
  {
    std::lock_guard<std::mutex> lock(totals_mutex_);
    totals_.add(st);
  }
  return st;
}

void LocalMapper::cull_recent_points(KeyFrame* kf, LocalMappingStats& st) {
  std::vector<MapPointPtr> keep;
  for (const MapPointPtr& mp : recent_) {
    if (mp->bad) continue;
    const int age = kf->id - mp->first_kf_id;
    if (mp->found_ratio() < 0.25 || (age >= 2 && mp->observations.size() <= 1)) {
      map_.erase_point(mp);
      ++st.culled_points;
    } else if (age < 3) {
      keep.push_back(mp);
    }
  }
  recent_.swap(keep);
}

void LocalMapper::triangulate(KeyFrame* kf1, LocalMappingStats& st) {
  if (options_.triangulation_neighbours == 0) return;
  const auto& cam = *kf1->cam;
  const double fx = cam.camera.fx(), fy = cam.camera.fy(), cx = cam.camera.cx(), cy = cam.camera.cy();
  const double baseline_virtual = cam.bf / fx;
  const auto& pyr = cam.pyramid;
  const Pose T1 = kf1->T_cam_world();
  const Eigen::Vector3d c1 = kf1->camera_center();
  for (KeyFrame* kf2 : kf1->best_covisibles(options_.triangulation_neighbours)) {
    if ((kf2->camera_center() - c1).norm() < baseline_virtual) continue;
    const Pose T2 = kf2->T_cam_world();
    const auto pairs = search_for_triangulation(*kf1, *kf2);
    Eigen::Matrix<double, 3, 4> P1, P2;
    P1 << T1.linear(), T1.translation();
    P2 << T2.linear(), T2.translation();
    for (const auto& [i1, i2] : pairs) {
      const Eigen::Vector2d& u1 = kf1->features.px[i1];
      const Eigen::Vector2d& u2 = kf2->features.px[i2];
      const Eigen::Vector3d xn1((u1.x() - cx) / fx, (u1.y() - cy) / fy, 1.0);
      const Eigen::Vector3d xn2((u2.x() - cx) / fx, (u2.y() - cy) / fy, 1.0);
      const Eigen::Vector3d ray1 = T1.linear().transpose() * xn1, ray2 = T2.linear().transpose() * xn2;
      const double cos_rays = ray1.dot(ray2) / (ray1.norm() * ray2.norm());
      const double d1 = kf1->features.depth_m[i1], d2 = kf2->features.depth_m[i2];
      const double cs1 = d1 > 0 ? std::cos(2 * std::atan2(baseline_virtual / 2, d1)) : 1.1;
      const double cs2 = d2 > 0 ? std::cos(2 * std::atan2(baseline_virtual / 2, d2)) : 1.1;
      const double cs = std::min(cs1, cs2);
      Eigen::Vector3d x;
      if (cos_rays < cs && cos_rays > 0 && (d1 <= 0 || d2 <= 0 || cos_rays < 0.9998)) {
        Eigen::Matrix4d A;
        A.row(0) = xn1.x() * P1.row(2) - P1.row(0);
        A.row(1) = xn1.y() * P1.row(2) - P1.row(1);
        A.row(2) = xn2.x() * P2.row(2) - P2.row(0);
        A.row(3) = xn2.y() * P2.row(2) - P2.row(1);
        const Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
        const Eigen::Vector4d h = svd.matrixV().col(3);
        if (std::abs(h(3)) < 1e-12) continue;
        x = h.head<3>() / h(3);
      } else if (d1 > 0 && cs1 < cs2) {
        x = kf1->unproject_world(i1);
      } else if (d2 > 0 && cs2 < cs1) {
        x = kf2->unproject_world(i2);
      } else {
        continue;
      }
      // In front of both, reprojection within the chi2 bounds, consistent scale.
      bool ok = true;
      for (int k = 0; k < 2 && ok; ++k) {
        const KeyFrame* f = k == 0 ? kf1 : kf2;
        const int i = k == 0 ? i1 : i2;
        const Eigen::Vector3d p = f->T_cam_world() * x;
        if (p.z() <= 0) {
          ok = false;
          break;
        }
        const double s2 = pyr.scale[f->features.octave[i]] * pyr.scale[f->features.octave[i]];
        const Eigen::Vector2d pr = f->cam->camera.project_undistorted(p);
        double e2 = (pr - f->features.px[i]).squaredNorm();
        if (f->features.depth_m[i] > 0) {
          const double er = pr.x() - f->cam->bf / p.z() - f->features.u_right[i];
          ok = e2 + er * er <= kChi2Stereo95 * s2;
        } else {
          ok = e2 <= kChi2Mono95 * s2;
        }
      }
      if (!ok) continue;
      const double dist1 = (x - c1).norm(), dist2 = (x - kf2->camera_center()).norm();
      if (dist1 < 1e-9 || dist2 < 1e-9) continue;
      const double ratio_dist = dist2 / dist1;
      const double ratio_oct = pyr.scale[kf1->features.octave[i1]] / pyr.scale[kf2->features.octave[i2]];
      if (ratio_dist * 1.5 < ratio_oct || ratio_dist > ratio_oct * 1.5) continue;
      MapPointPtr mp = map_.add_point(x, kf1);
      Map::add_observation(mp, kf1, i1);
      Map::add_observation(mp, kf2, i2);
      mp->update_descriptor();
      mp->update_normal_and_depth();
      recent_.push_back(mp);
      ++st.new_points;
    }
  }
}

void LocalMapper::fuse(KeyFrame* kf, LocalMappingStats& st) {
  if (options_.fusion_neighbours == 0) return;
  std::vector<KeyFrame*> targets;
  std::set<KeyFrame*> seen{kf};
  for (KeyFrame* n : kf->best_covisibles(options_.fusion_neighbours)) {
    if (seen.insert(n).second) targets.push_back(n);
  }
  const size_t first = targets.size();
  for (size_t i = 0; i < first; ++i)
    for (KeyFrame* n2 : targets[i]->best_covisibles(5))
      if (seen.insert(n2).second) targets.push_back(n2);
  for (KeyFrame* t : targets) {
    std::vector<MapPointPtr> mine;
    for (const auto& mp : kf->points)
      if (mp && !mp->bad) mine.push_back(mp);
    st.fused += fuse_points(map_, t, mine, 3.0);
  }
  std::vector<MapPointPtr> theirs;  // each once, in order of first sight
  for (KeyFrame* t : targets)
    for (const auto& mp : t->points)
      if (mp && !mp->bad && mp->fuse_mark != kf->id) {
        mp->fuse_mark = kf->id;
        theirs.push_back(mp);
      }
  st.fused += fuse_points(map_, kf, theirs, 3.0);
  for (const auto& mp : kf->points)
    if (mp && !mp->bad) {
      mp->update_descriptor();
      mp->update_normal_and_depth();
    }
  Map::update_connections(kf);
}

void LocalMapper::cull_keyframes(KeyFrame* kf, LocalMappingStats& st) {
  const double th_depth = kf->cam->th_depth_m;
  for (KeyFrame* c : kf->best_covisibles(-1)) {
    if (c->map_origin || c->bad || c == kf) continue;
    int n_points = 0, redundant = 0;
    for (size_t i = 0; i < c->points.size(); ++i) {
      const MapPointPtr& mp = c->points[i];
      if (!mp || mp->bad) continue;
      const double d = c->features.depth_m[i];
      if (d <= 0 || d > th_depth) continue;  // only close points make a keyframe redundant
      ++n_points;
      if (mp->observations.size() <= 3) continue;
      const int lvl = c->features.octave[i];
      int others = 0;
      for (const auto& [o, idx] : mp->observations) {
        if (o == c || o->bad) continue;
        if (o->features.octave[idx] <= lvl + 1) ++others;
        if (others >= 3) break;
      }
      if (others >= 3) ++redundant;
    }
    if (n_points > 0 && redundant > options_.cull_ratio * n_points) {
      map_.cull_keyframe(c);
      ++st.culled_keyframes;
    }
  }
}

void LocalMapper::start() {
  if (thread_.joinable()) return;
  stop_ = false;
  // At the caller's priority: starved, local mapping would leave the tracker a stale local map.
  thread_ = std::thread([this] {
    name_this_thread("sm-localmap");
    run();
  });
}

void LocalMapper::enqueue(KeyFrame* kf) {
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    queue_.push_back(kf);
  }
  queue_cv_.notify_one();
}

bool LocalMapper::idle() const {
  std::lock_guard<std::mutex> lock(queue_mutex_);
  return queue_.empty() && !busy_;
}

size_t LocalMapper::queued() const {
  std::lock_guard<std::mutex> lock(queue_mutex_);
  return queue_.size();
}

void LocalMapper::run() {
  for (;;) {
    KeyFrame* kf = nullptr;
    {
      std::unique_lock<std::mutex> lock(queue_mutex_);
      queue_cv_.wait(lock, [&] { return (stop_ && !paused_) || (!queue_.empty() && !paused_); });
      if (queue_.empty()) return;  // stop_ and nothing left
      kf = queue_.front();
      queue_.pop_front();
      busy_ = true;
    }
    process(kf);
    if (on_processed) on_processed(kf);
    std::lock_guard<std::mutex> lock(queue_mutex_);
    busy_ = false;
    idle_cv_.notify_all();
  }
}

void LocalMapper::pause() {
  std::unique_lock<std::mutex> lock(queue_mutex_);
  if (!thread_.joinable()) return;
  paused_ = true;
  abort_ba_ = true;
  idle_cv_.wait(lock, [&] { return !busy_; });
}

void LocalMapper::resume() {
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    paused_ = false;
  }
  queue_cv_.notify_all();
}

void LocalMapper::stop() {
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    stop_ = true;
    paused_ = false;
  }
  queue_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

}  // namespace seamesh::tracking
