#include "seamesh/tracking/map.h"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <exception>
#include <iterator>
#include <thread>
#include <string>

#include "seamesh/core/error.h"
#include "seamesh/core/heap_tuning.h"
#include "seamesh/core/thread_priority.h"

namespace seamesh::tracking {

int MapPoint::predict_level(double dist, const ScalePyramid& pyr) const {
  if (dist <= 0 || max_distance <= 0) return 0;
  const int l = static_cast<int>(std::ceil(std::log(max_distance / dist) / pyr.log_scale_factor));
  return std::clamp(l, 0, pyr.levels() - 1);
}

void MapPoint::update_descriptor() {
  // The medoid of the most recent 20 observations: bounded cost for points
  // seen by many keyframes, and recent views describe what the tracker sees.
  // (Fixed-size scratch: called for thousands of points per keyframe.)
  constexpr int kMax = 20;
  const uchar* d[kMax];
  int n = 0;
  for (auto it = observations.rbegin(); it != observations.rend() && n < kMax; ++it)
    if (!it->first->bad) d[n++] = it->first->features.descriptors.ptr<uchar>(it->second);
  if (n == 0) return;
  int best = 0, best_median = 1 << 30;
  int dist[kMax];
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) dist[j] = hamming(d[i], d[j]);
    std::nth_element(dist, dist + (n - 1) / 2, dist + n);
    const int med = dist[(n - 1) / 2];
    if (med < best_median) {
      best_median = med;
      best = i;
    }
  }
  descriptor.create(1, 32, CV_8U);
  std::copy(d[best], d[best] + 32, descriptor.ptr<uchar>());
}

void MapPoint::update_normal_and_depth() {
  if (observations.empty() || !ref_kf) return;
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  int count = 0;
  for (const auto& [kf, idx] : observations) {
    if (kf->bad) continue;
    const Eigen::Vector3d v = p_world - kf->camera_center();
    if (v.norm() > 1e-9) n += v.normalized();
    ++count;
  }
  if (count == 0) return;
  normal = n.normalized();
  auto it = observations.find(ref_kf);
  if (it == observations.end()) {
    ref_kf = observations.begin()->first;
    it = observations.begin();
  }
  const double dist = (p_world - ref_kf->camera_center()).norm();
  const auto& pyr = ref_kf->cam->pyramid;
  const int level = ref_kf->features.octave[it->second];
  max_distance = dist * pyr.scale[level];
  min_distance = max_distance / pyr.scale[pyr.levels() - 1];
}

bool MapPoint::normal_and_depth(const Eigen::Vector3d& p_world, const Eigen::Vector3d* centres, size_t n_centres,
                                const Eigen::Vector3d& ref_centre, int ref_level, const ScalePyramid& pyr,
                                Eigen::Vector3d& normal, double& min_distance, double& max_distance) {
  if (n_centres == 0) return false;
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n_centres; ++i) {
    const Eigen::Vector3d v = p_world - centres[i];
    if (v.norm() > 1e-9) n += v.normalized();
  }
  normal = n.normalized();
  const double dist = (p_world - ref_centre).norm();
  max_distance = dist * pyr.scale[ref_level];
  min_distance = max_distance / pyr.scale[pyr.levels() - 1];
  return true;
}

KeyFrame::KeyFrame(int id, const Frame& f)
    : id(id), frame_id(f.id), stamp_s(f.stamp_s), features(f.features), grid(f.grid), points(f.size()),
      cam(f.cam), gray_small(f.gray_small), T_cam_world_(f.T_cam_world) {
  features.descriptors = f.features.descriptors.clone();
}

Pose KeyFrame::resolved_T_cam_world() const {
  const KeyFrame* k = this;
  Pose T = Pose::Identity();
  for (int guard = 0; k->bad && k->parent && guard < 100000; ++guard) {
    T = T * k->T_cam_parent;
    k = k->parent;
  }
  return T * k->T_cam_world_;
}

std::vector<KeyFrame*> KeyFrame::best_covisibles(int n) const {
  std::vector<std::pair<int, KeyFrame*>> v;
  for (const auto& [kf, w] : connections)
    if (!kf->bad) v.emplace_back(w, kf);
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second->id < b.second->id;
  });
  std::vector<KeyFrame*> out;
  for (const auto& p : v) {
    if (n >= 0 && static_cast<int>(out.size()) >= n) break;
    out.push_back(p.second);
  }
  return out;
}

int KeyFrame::count_tracked_points(int min_obs) const {
  int n = 0;
  for (const auto& mp : points)
    if (mp && !mp->bad && static_cast<int>(mp->observations.size()) >= min_obs) ++n;
  return n;
}

bool KeyFrame::project(const Eigen::Vector3d& p_world, Eigen::Vector2d& px, double& u_right, double& depth) const {
  return cam->project(T_cam_world_, p_world, px, u_right, depth);
}

Eigen::Vector3d KeyFrame::unproject_world(int i) const {
  return T_cam_world_.inverse() * cam->camera.unproject_undistorted(features.px[i], features.depth_m[i]);
}

KeyFrame* Map::add_keyframe(const Frame& f) {
  keyframes_.push_back(std::make_shared<KeyFrame>(next_kf_id_++, f));
  ++live_;
  KeyFrame* kf = keyframes_.back().get();
  kf->map_id = current_map_id_;
  kf->map_origin = origin_of_map_ != current_map_id_;
  origin_of_map_ = current_map_id_;
  Segment& seg = segment(kf->map_id);
  if (!seg.keyframe_ids.empty()) {
    const KeyFrame* prev = keyframes_[seg.keyframe_ids.back()].get();
    kf->path_m = prev->path_m + (kf->camera_center() - prev->resolved_T_cam_world().inverse().translation()).norm();
  }
  seg.keyframe_ids.push_back(kf->id);
  ++seg.live;
  return kf;
}

Map::Segment& Map::segment(int map_id) {
  if (map_id < 0) throw Error("map segment id " + std::to_string(map_id) + " is negative");
  if (map_id >= static_cast<int>(segments_.size())) segments_.resize(map_id + 1);
  return segments_[map_id];
}

int Map::num_keyframes_in_map(int map_id) const {
  return map_id >= 0 && map_id < static_cast<int>(segments_.size()) ? segments_[map_id].live : 0;
}

const std::vector<int>& Map::keyframes_of_map(int map_id) const {
  static const std::vector<int> none;
  return map_id >= 0 && map_id < static_cast<int>(segments_.size()) ? segments_[map_id].keyframe_ids : none;
}

void Map::merge_map(int from, int into) {
  if (from == into) return;
  segment(std::max(from, into));  // sized first: the two references below stay valid
  Segment& src = segment(from);
  Segment& dst = segment(into);
  if (!src.keyframe_ids.empty()) {
    // The path runs on from into's newest keyframe across the gap to from's first.
    double offset = 0;
    if (!dst.keyframe_ids.empty()) {
      const KeyFrame* last = keyframes_[dst.keyframe_ids.back()].get();
      const KeyFrame* first = keyframes_[src.keyframe_ids.front()].get();
      offset = last->path_m - first->path_m +
               (first->resolved_T_cam_world().inverse().translation() - last->resolved_T_cam_world().inverse().translation()).norm();
    }
    for (int id : src.keyframe_ids) {
      KeyFrame* k = keyframes_[id].get();
      k->map_id = into;
      k->map_origin = false;
      k->path_m += offset;
    }
    std::vector<int> ids;
    ids.reserve(dst.keyframe_ids.size() + src.keyframe_ids.size());
    std::merge(dst.keyframe_ids.begin(), dst.keyframe_ids.end(), src.keyframe_ids.begin(), src.keyframe_ids.end(),
               std::back_inserter(ids));
    dst.keyframe_ids = std::move(ids);
    dst.live += src.live;
  }
  src = Segment{};
  if (current_map_id_ == from) continue_map(into);
}

MapPointPtr Map::add_point(const Eigen::Vector3d& p_world, KeyFrame* ref) {
  auto mp = std::make_shared<MapPoint>(next_point_id_++, p_world, ref, ref ? ref->id : -1);
  points_[mp->id] = mp;
  return mp;
}

void Map::add_observation(const MapPointPtr& mp, KeyFrame* kf, int idx) {
  mp->observations[kf] = idx;
  kf->points[idx] = mp;
}

void Map::erase_observation(const MapPointPtr& mp, KeyFrame* kf) {
  auto it = mp->observations.find(kf);
  if (it == mp->observations.end()) return;
  if (kf->points[it->second] == mp) kf->points[it->second] = nullptr;
  mp->observations.erase(it);
  if (mp->ref_kf == kf && !mp->observations.empty()) mp->ref_kf = mp->observations.begin()->first;
}

void Map::erase_point(const MapPointPtr& mp) {
  if (!mp) return;
  mp->bad = true;
  for (const auto& [kf, idx] : mp->observations)
    if (kf->points[idx] == mp) kf->points[idx] = nullptr;
  mp->observations.clear();
  points_.erase(mp->id);
}

void Map::replace_point(const MapPointPtr& a, const MapPointPtr& b) {
  if (a == b || !a || !b) return;
  auto obs = a->observations;
  for (const auto& [kf, idx] : obs) {
    if (kf->points[idx] == a) kf->points[idx] = nullptr;
    if (b->observations.count(kf) == 0) add_observation(b, kf, idx);
  }
  b->n_visible += a->n_visible;
  b->n_found += a->n_found;
  a->observations.clear();
  a->bad = true;
  a->replaced = b;
  points_.erase(a->id);
  b->update_descriptor();
}

void Map::update_connections(KeyFrame* kf) {
  KeyFrameIndexMap counter;
  for (const auto& mp : kf->points) {
    if (!mp || mp->bad) continue;
    for (const auto& [other, idx] : mp->observations)
      if (other != kf && !other->bad) ++counter[other];
  }
  for (auto& [other, w] : kf->connections) other->connections.erase(kf);
  kf->connections.clear();
  if (counter.empty()) return;
  KeyFrame* best = nullptr;
  int best_w = 0;
  for (const auto& [other, w] : counter)
    if (w > best_w) {
      best_w = w;
      best = other;
    }
  for (const auto& [other, w] : counter)
    if (w >= 15 || other == best) {
      kf->connections[other] = w;
      other->connections[kf] = w;
    }
}

void Map::cull_keyframe(KeyFrame* kf) {
  if (kf->bad || kf->map_origin) return;
  // Parent: the best covisible live keyframe (never a culled one, so the
  // parent chains never loop).
  KeyFrame* parent = nullptr;
  for (KeyFrame* c : kf->best_covisibles(-1))
    if (!c->bad) {
      parent = c;
      break;
    }
  if (!parent) parent = keyframes_[0].get();
  for (auto& [other, w] : kf->connections) other->connections.erase(kf);
  kf->connections.clear();
  for (const MapPointPtr& mp : std::vector<MapPointPtr>(kf->points))  // a copy: erasing edits kf->points
    if (mp) {
      erase_observation(mp, kf);
      if (mp->observations.empty()) erase_point(mp);
      else {
        mp->update_normal_and_depth();
      }
    }
  kf->T_cam_parent = kf->T_cam_world() * parent->resolved_T_cam_world().inverse();
  kf->parent = parent;
  kf->bad = true;
  --live_;
  --segment(kf->map_id).live;
  // Free the heavy per-feature data; the pose is all a culled keyframe keeps.
  kf->features = Features{};
  kf->points.clear();
  kf->grid = FeatureGrid{};
}

void FrameGate::enter(long frame_id) {
  frame_.store(frame_id, std::memory_order_relaxed);
  inside_.store(true, std::memory_order_relaxed);
}

void FrameGate::leave() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    inside_.store(false, std::memory_order_relaxed);
  }
  left_.notify_all();
}

void FrameGate::wait(long& seen, double max_wait_ms) const {
  const long f = frame_.load(std::memory_order_relaxed);
  if (f == seen) return;  // waited for this frame already
  seen = f;
  std::unique_lock<std::mutex> lock(mutex_);
  left_.wait_for(lock, std::chrono::duration<double, std::milli>(max_wait_ms),
                 [&] { return !inside_.load(std::memory_order_relaxed) || frame_.load(std::memory_order_relaxed) != f; });
}

void run_at_lowest_priority(const std::function<void()>& fn) {
  std::exception_ptr error;
  std::thread t([&] {
    name_this_thread("sm-solve");
    use_own_heap_arena();  // best effort: with glibc's malloc it shares the tracker's
    register_background_thread();
    lower_this_thread_priority(19);  // best effort: where refused, fn runs at the caller's priority
    try {
      fn();
    } catch (...) {
      error = std::current_exception();
    }
  });
  t.join();
  if (error) std::rethrow_exception(error);
}

std::unique_lock<std::mutex> Map::lock_for_tracking() const {
  ++tracker_waiting_;
  std::unique_lock<std::mutex> lock(mutex);
  --tracker_waiting_;
  return lock;
}

bool Map::yield(std::unique_lock<std::mutex>& lock) const {
  if (tracker_waiting_.load() == 0) return false;
  lock.unlock();
  // The tracker holds the mutex from the moment it stops waiting.
  while (tracker_waiting_.load() > 0) std::this_thread::yield();
  lock.lock();
  return true;
}

std::vector<KeyFrame*> Map::keyframes() const {
  std::vector<KeyFrame*> out;
  for (const auto& k : keyframes_)
    if (!k->bad) out.push_back(k.get());
  return out;
}

std::vector<KeyFrame*> Map::all_keyframes() const {
  std::vector<KeyFrame*> out;
  for (const auto& k : keyframes_) out.push_back(k.get());
  return out;
}

KeyFrame* Map::keyframe(int id) const {
  if (id < 0 || id >= static_cast<int>(keyframes_.size())) return nullptr;
  return keyframes_[id].get();
}

}  // namespace seamesh::tracking
