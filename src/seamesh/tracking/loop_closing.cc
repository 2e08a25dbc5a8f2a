#include "seamesh/tracking/loop_closing.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core/eigen.hpp>
#include <optional>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "seamesh/core/error.h"
#include "seamesh/core/timer.h"
#include "seamesh/tracking/matcher.h"
#include "seamesh/tracking/optimizer.h"
#include "seamesh/tracking/relocalisation.h"

namespace seamesh::tracking {

namespace {
// ORB-SLAM2's loop-detection constants (LoopClosing.cc, KeyFrameDatabase.cc).
// Candidates share at least this share of the best candidate's common words.
constexpr double kMinCommonWordsRatio = 0.8;
// Groups whose summed score reaches this share of the best group's are kept.
constexpr double kMinGroupScoreRatio = 0.75;
// Covisibles of a candidate that form its group.
constexpr int kGroupCovisibles = 10;
// Covisibles of the matched keyframe whose points are fused into the loop side.
constexpr int kLoopCovisibles = 10;
// Window for the fusion of the loop's points, px at level 0 (ORB-SLAM2's 4).
constexpr double kFuseTh = 4.0;
// Descriptor matches with a candidate to try it (ORB-SLAM2's 20).
constexpr int kMinMatches = 20;

double rotation_deg(const Pose& T) {
  return Eigen::AngleAxisd(T.linear()).angle() * 180.0 / M_PI;
}
}  // namespace

LoopCloser::LoopCloser(Map& map, LocalMapper& local_mapper, const Vocabulary& vocabulary, const FrameCamera& cam,
                       const LoopClosingOptions& options)
    : map_(map), local_mapper_(local_mapper), voc_(vocabulary), cam_(cam), opt_(options) {
  opt_.check();
}

LoopCloser::~LoopCloser() { stop(); }

std::vector<KeyFrame*> LoopCloser::detect(KeyFrame* kf) {
  // Caller holds map_.mutex.
  std::vector<KeyFrame*> out;
  int in_segment = 0;
  for (KeyFrame* k : map_.keyframes()) in_segment += k->map_id == kf->map_id;
  if (in_segment < opt_.min_keyframes_between || (last_closure_kf_ >= 0 && kf->id - last_closure_kf_ < opt_.min_keyframes_between)) {
    consistent_groups_.clear();
    return out;
  }
  // The lowest score of the covisible neighbours: a loop must look at least
  // as much like this keyframe as its own neighbours do.
  std::unordered_set<int> connected{kf->id};
  double min_score = 1.0;
  bool any = false;
  for (const auto& [c, w] : kf->connections) {
    connected.insert(c->id);
    if (c->bad || c->bow.entries.empty()) continue;
    min_score = std::min(min_score, Vocabulary::score(kf->bow, c->bow));
    any = true;
  }
  if (!any) min_score = 0.0;
  Stopwatch sw;
  std::vector<int> culled;  // keyframes culled since they were indexed: dropped from the database
  const auto cands = db_.query(
      kf->bow,
      [&](int id) {
        if (connected.count(id)) return false;
        const KeyFrame* k = map_.keyframe(id);
        if (k && k->bad) culled.push_back(id);
        return k && !k->bad;
      },
      kMinCommonWordsRatio, min_score);
  for (int id : culled) db_.erase(id);
  stats_.query_ms += sw.elapsed_ms();
  ++stats_.queries;
  stats_.candidates += static_cast<int>(cands.size());
  // Group by covisibility: a place is a neighbourhood of keyframes.
  std::unordered_map<int, double> score_of;
  for (const auto& c : cands) score_of[c.keyframe_id] = c.score;
  struct Group {
    KeyFrame* best;
    double best_score, acc;
  };
  std::vector<Group> groups;
  double best_acc = 0;
  for (const auto& c : cands) {
    KeyFrame* k = map_.keyframe(c.keyframe_id);
    Group g{k, c.score, c.score};
    for (KeyFrame* n : k->best_covisibles(kGroupCovisibles)) {
      auto it = score_of.find(n->id);
      if (it == score_of.end()) continue;
      g.acc += it->second;
      if (it->second > g.best_score) {
        g.best = n;
        g.best_score = it->second;
      }
    }
    best_acc = std::max(best_acc, g.acc);
    groups.push_back(g);
  }
  std::vector<KeyFrame*> reps;
  std::set<int> seen;
  std::sort(groups.begin(), groups.end(), [](const Group& a, const Group& b) {
    return a.acc != b.acc ? a.acc > b.acc : a.best->id < b.best->id;
  });
  for (const auto& g : groups)
    if (g.acc >= kMinGroupScoreRatio * best_acc && seen.insert(g.best->id).second) reps.push_back(g.best);
  // Consistency over consecutive keyframes.
  std::vector<std::pair<std::vector<int>, int>> next;
  std::vector<char> prev_used(consistent_groups_.size(), 0);
  for (KeyFrame* r : reps) {
    std::vector<int> group{r->id};
    for (const auto& [n, w] : r->connections) group.push_back(n->id);
    std::sort(group.begin(), group.end());
    bool consistent = false, enough = false;
    for (size_t p = 0; p < consistent_groups_.size(); ++p) {
      const auto& pg = consistent_groups_[p].first;
      std::vector<int> common;
      std::set_intersection(group.begin(), group.end(), pg.begin(), pg.end(), std::back_inserter(common));
      if (common.empty()) continue;
      consistent = true;
      const int count = consistent_groups_[p].second + 1;
      if (!prev_used[p]) {
        next.emplace_back(group, count);
        prev_used[p] = 1;
      }
      if (count >= opt_.consistency && !enough) {
        out.push_back(r);
        enough = true;
      }
    }
    if (!consistent) {
      next.emplace_back(group, 0);
      if (opt_.consistency == 0) out.push_back(r);
    }
  }
  consistent_groups_ = std::move(next);
  stats_.consistent += static_cast<int>(out.size());
  return out;
}

bool LoopCloser::plausible(KeyFrame* kf, KeyFrame* match, const Pose& T_new) const {
  if (!(opt_.max_drift > 0)) return true;
  std::lock_guard<std::mutex> lock(map_.mutex);
  // The path flown between the two keyframes, through every keyframe made in
  // between (culled ones too: they keep their place on the path). A merge
  // adds the old segment's path from the match to its end, the new one's
  // from its origin, and the gap between the two at the speed flown before it.
  auto path = [&](int map_id, int from_id, int to_id, const KeyFrame** first, const KeyFrame** last) {
    double m = 0;
    const KeyFrame* prev = nullptr;
    for (KeyFrame* k : map_.all_keyframes()) {
      if (k->id < from_id || k->id > to_id || k->map_id != map_id) continue;
      if (prev) m += (k->resolved_T_cam_world().inverse().translation() - prev->resolved_T_cam_world().inverse().translation()).norm();
      if (!prev && first) *first = k;
      prev = k;
    }
    if (last) *last = prev;
    return m;
  };
  const double correction_m = (T_new.inverse().translation() - kf->camera_center()).norm();
  if (match->map_id == kf->map_id)
    return correction_m <= opt_.max_drift * path(kf->map_id, match->id, kf->id, nullptr, nullptr) + opt_.max_drift_floor_m;
  const KeyFrame *old_last = nullptr, *new_first = nullptr;
  double path_m = path(match->map_id, match->id, kf->id, nullptr, &old_last);
  path_m += path(kf->map_id, 0, kf->id, &new_first, nullptr);
  if (!old_last || !new_first) return false;
  // Speed over the old segment's last keyframes (up to 10).
  const KeyFrame* from = nullptr;
  int n = 0;
  const std::vector<KeyFrame*> all = map_.all_keyframes();
  for (auto it = all.rbegin(); it != all.rend(); ++it) {
    const KeyFrame* k = *it;
    if (k->map_id != match->map_id || k->id > old_last->id) continue;
    from = k;
    if (++n >= 10) break;
  }
  double speed = 0;
  if (from && old_last->stamp_s > from->stamp_s)
    speed = path(match->map_id, from->id, old_last->id, nullptr, nullptr) / (old_last->stamp_s - from->stamp_s);
  // The motion over the gap is unknown: allowed in full at that speed.
  const double gap_m = speed * std::max(0.0, new_first->stamp_s - old_last->stamp_s);
  return correction_m <= opt_.max_drift * path_m + gap_m + opt_.max_drift_floor_m;
}

void LoopCloser::process(KeyFrame* kf) {
  if (!opt_.enabled) return;
  Stopwatch sw;
  BowVector bow;
  FeatureVector fv;
  {
    std::lock_guard<std::mutex> lock(map_.mutex);
    if (kf->bad) return;
  }
  // Features are fixed once the keyframe exists: no lock needed to read them.
  voc_.transform(kf->features.descriptors, bow, fv, opt_.direct_levels_up);
  std::vector<KeyFrame*> cands;
  {
    std::lock_guard<std::mutex> lock(map_.mutex);
    kf->bow = std::move(bow);
    kf->feature_vector = std::move(fv);
    ++stats_.keyframes;
    cands = detect(kf);
  }
  db_.add(kf->id, kf->bow);
  if (cands.empty()) return;
  cv::Mat K;
  cv::eigen2cv(cam_.camera.K(), K);
  for (KeyFrame* cand : cands) {
    Stopwatch vw;
    Frame q;
    int inliers = 0;
    {
      std::lock_guard<std::mutex> lock(map_.mutex);
      if (kf->bad || cand->bad) continue;
      q = frame_of_keyframe(*kf);
      LocaliseOptions lo;
      lo.min_matches = kMinMatches;
      lo.target_inliers = opt_.min_inliers;
      lo.always_extend = true;
      lo.count_visible = false;
      lo.seed = kf->id;
      inliers = localise_against(q, *cand, K, lo);
    }
    stats_.verify_ms += vw.elapsed_ms();
    if (inliers < opt_.min_inliers) {
      ++stats_.rejected;
      continue;
    }
    if (!plausible(kf, cand, q.T_cam_world)) {
      ++stats_.implausible;
      continue;
    }
    ++stats_.verified;
    // The matched points of the loop side, per keypoint of kf.
    correct(kf, cand, q.T_cam_world, q.points, inliers, sw.elapsed_ms());
    break;
  }
}

void LoopCloser::correct(KeyFrame* kf, KeyFrame* match, const Pose& T_new, const std::vector<MapPointPtr>& matched,
                         int inliers, double t0_ms) {
  Stopwatch sw;
  local_mapper_.pause();
  LoopEvent ev;
  std::vector<KeyFrame*> nodes;
  std::vector<Pose> snap;
  std::vector<char> fixed;
  std::vector<PoseGraphEdge> edges;
  int target_map = 0;
  {
    std::lock_guard<std::mutex> lock(map_.mutex);
    const bool merge = match->map_id != kf->map_id;
    target_map = match->map_id;
    ev.kind = merge ? "merge" : "loop";
    ev.keyframe_id = kf->id;
    ev.frame_id = kf->frame_id;
    ev.stamp_s = kf->stamp_s;
    ev.matched_keyframe_id = match->id;
    ev.matched_frame_id = match->frame_id;
    ev.inliers = inliers;
    ev.map_from = kf->map_id;
    ev.map_into = match->map_id;
    const Pose T_old = kf->T_cam_world();
    // The world-frame correction: x_new = C x_old.
    const Pose C = T_new.inverse() * T_old;
    ev.correction_m = (T_new.inverse().translation() - T_old.inverse().translation()).norm();
    ev.correction_deg = rotation_deg(C);
    // The keyframes that move rigidly with kf: its covisible neighbourhood,
    // or for a merge the whole active segment.
    std::vector<KeyFrame*> group;
    if (merge) {
      for (KeyFrame* k : map_.all_keyframes())
        if (k->map_id == kf->map_id) group.push_back(k);
    } else {
      group.push_back(kf);
      for (const auto& [c, w] : kf->connections)
        if (!c->bad && c->map_id == kf->map_id) group.push_back(c);
    }
    std::unordered_map<const KeyFrame*, Pose> old_pose;
    std::set<MapPoint*> moved;
    for (KeyFrame* g : group) {
      if (g->bad) continue;  // culled: follows its parent
      old_pose[g] = g->T_cam_world();
      g->set_pose(g->T_cam_world() * C.inverse());
    }
    if (merge) {
      for (const auto& [id, mp] : map_.points())
        if (!mp->bad && mp->ref_kf && mp->ref_kf->map_id == kf->map_id) {
          mp->p_world = C * mp->p_world;
          moved.insert(mp.get());
        }
      for (KeyFrame* g : group) {
        g->map_id = match->map_id;
        g->map_origin = false;
      }
      if (map_.current_map_id() == ev.map_from) map_.continue_map(match->map_id);
    } else {
      for (KeyFrame* g : group)
        for (const auto& mp : g->points)
          if (mp && !mp->bad && moved.insert(mp.get()).second) mp->p_world = C * mp->p_world;
    }
    for (MapPoint* mp : moved) mp->update_normal_and_depth();
    ev.keyframes_moved = static_cast<int>(old_pose.size());
    // Connections before the fusion: what is new afterwards is the loop.
    std::map<KeyFrame*, std::set<KeyFrame*>, KeyFrameLess> before;
    std::vector<KeyFrame*> local{kf};
    for (const auto& [c, w] : kf->connections)
      if (!c->bad) local.push_back(c);
    for (KeyFrame* g : local)
      for (const auto& [c, w] : g->connections) before[g].insert(c);
    // The verified matches: kf's keypoints take the loop side's points.
    for (size_t i = 0; i < matched.size() && i < kf->points.size(); ++i) {
      MapPointPtr m = matched[i];
      while (m && m->bad && m->replaced) m = m->replaced;
      if (!m || m->bad || !m->in_map) continue;
      const MapPointPtr cur = kf->points[i];
      if (cur == m) continue;
      if (cur && !cur->bad) {
        map_.replace_point(cur, m);
        ++ev.points_fused;
      } else if (!m->observations.count(kf)) {
        Map::add_observation(m, kf, static_cast<int>(i));
        m->update_descriptor();
      }
    }
    // Fuse the loop side's points into the corrected neighbourhood.
    std::vector<MapPointPtr> loop_points;
    {
      std::set<MapPoint*> uniq;
      std::vector<KeyFrame*> around = match->best_covisibles(kLoopCovisibles);
      around.push_back(match);
      for (KeyFrame* a : around)
        for (const auto& mp : a->points)
          if (mp && !mp->bad && uniq.insert(mp.get()).second) loop_points.push_back(mp);
    }
    for (KeyFrame* g : local) ev.points_fused += fuse_points(map_, g, loop_points, kFuseTh);
    for (KeyFrame* g : local) Map::update_connections(g);
    Map::update_connections(match);
    kf->loop_edges.insert(match);
    match->loop_edges.insert(kf);
    // The essential graph of the target segment.
    for (KeyFrame* k : map_.keyframes())
      if (k->map_id == target_map) nodes.push_back(k);
    std::unordered_map<const KeyFrame*, int> index;
    for (size_t i = 0; i < nodes.size(); ++i) index[nodes[i]] = static_cast<int>(i);
    snap.resize(nodes.size());
    fixed.assign(nodes.size(), 0);
    for (size_t i = 0; i < nodes.size(); ++i) snap[i] = nodes[i]->T_cam_world();
    fixed[0] = 1;  // the segment's gauge
    fixed[index[match]] = 1;
    // Odometry-side edges are measured with the poses before the correction
    // (they hold the drift-free local shape); loop edges with the corrected ones.
    auto measured = [&](const KeyFrame* k) { auto it = old_pose.find(k); return it != old_pose.end() ? it->second : k->T_cam_world(); };
    auto is_loop_pair = [&](KeyFrame* a, KeyFrame* b) {
      auto ia = before.find(a), ib = before.find(b);
      const bool a_new = ia != before.end() && !ia->second.count(b);
      const bool b_new = ib != before.end() && !ib->second.count(a);
      return a_new || b_new;
    };
    std::set<std::pair<int, int>> have;
    auto add = [&](KeyFrame* a, KeyFrame* b, bool loop) {
      const int i = index.at(a), j = index.at(b);
      if (!have.insert({std::min(i, j), std::max(i, j)}).second) return;
      const Pose Ti = loop ? a->T_cam_world() : measured(a), Tj = loop ? b->T_cam_world() : measured(b);
      edges.push_back({i, j, Ti * Tj.inverse(), 1.0});
    };
    for (size_t i = 1; i < nodes.size(); ++i) {
      KeyFrame* k = nodes[i];
      // Spanning tree: the strongest older non-loop connection, else the previous keyframe.
      KeyFrame* parent = nullptr;
      int best_w = -1;
      for (const auto& [c, w] : k->connections)
        if (!c->bad && c->id < k->id && index.count(c) && !is_loop_pair(k, c) && w > best_w) {
          best_w = w;
          parent = c;
        }
      add(k, parent ? parent : nodes[i - 1], false);
      for (const auto& [c, w] : k->connections) {
        if (c->bad || !index.count(c)) continue;
        const bool loop = is_loop_pair(k, c);
        if (loop || w >= opt_.strong_covisibility) add(k, c, loop);
      }
      for (KeyFrame* c : k->loop_edges)
        if (!c->bad && index.count(c)) add(k, c, c == match && k == kf);
    }
  }
  std::vector<Pose> solved = snap;
  optimize_pose_graph(solved, fixed, edges, opt_.pose_graph_iterations);
  {
    std::lock_guard<std::mutex> lock(map_.mutex);
    std::unordered_map<const KeyFrame*, Pose> motion;  // x -> M x, world frame
    for (size_t i = 0; i < nodes.size(); ++i) {
      if (nodes[i]->bad) continue;
      motion[nodes[i]] = solved[i].inverse() * snap[i];
      nodes[i]->set_pose(solved[i]);
    }
    // Keyframes the tracker made meanwhile (real-time mode) follow the newest node.
    const Pose M_new = motion.count(kf) ? motion[kf] : Pose::Identity();
    for (KeyFrame* k : map_.keyframes())
      if (k->map_id == target_map && !motion.count(k)) {
        k->set_pose(k->T_cam_world() * M_new.inverse());
        motion[k] = M_new;
      }
    for (const auto& [id, mp] : map_.points()) {
      if (mp->bad || !mp->ref_kf) continue;
      const KeyFrame* r = mp->ref_kf;
      while (r && r->bad && r->parent) r = r->parent;
      auto it = r ? motion.find(r) : motion.end();
      if (it == motion.end()) continue;
      mp->p_world = it->second * mp->p_world;
      mp->update_normal_and_depth();
    }
    last_closure_kf_ = kf->id;
    consistent_groups_.clear();
  }
  local_mapper_.resume();
  ev.time_ms = t0_ms + sw.elapsed_ms();
  if (opt_.global_ba) {
    GlobalBaOptions go;
    go.iterations_robust = go.iterations_refine = opt_.global_ba_iterations;
    go.map_id = target_map;
    go.unlocked = thread_.joinable();
    go.pause_writers = [this] { local_mapper_.pause(); };
    go.resume_writers = [this] { local_mapper_.resume(); };
    Stopwatch gw;
    global_bundle_adjustment(map_, go);
    ev.global_ba_ms = gw.elapsed_ms();
  }
  std::lock_guard<std::mutex> lock(events_mutex_);
  events_.push_back(ev);
}

void LoopCloser::start() {
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = std::thread([this] { run(); });
}

void LoopCloser::enqueue(KeyFrame* kf) {
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    queue_.push_back(kf);
  }
  queue_cv_.notify_one();
}

bool LoopCloser::idle() const {
  std::lock_guard<std::mutex> lock(queue_mutex_);
  return queue_.empty() && !busy_;
}

void LoopCloser::run() {
  for (;;) {
    KeyFrame* kf = nullptr;
    {
      std::unique_lock<std::mutex> lock(queue_mutex_);
      queue_cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;
      kf = queue_.front();
      queue_.pop_front();
      busy_ = true;
    }
    process(kf);
    std::lock_guard<std::mutex> lock(queue_mutex_);
    busy_ = false;
  }
}

void LoopCloser::stop() {
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    stop_ = true;
  }
  queue_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

std::vector<LoopEvent> LoopCloser::events() const {
  std::lock_guard<std::mutex> lock(events_mutex_);
  return events_;
}

size_t LoopCloser::num_events() const {
  std::lock_guard<std::mutex> lock(events_mutex_);
  return events_.size();
}

LoopClosingStats LoopCloser::stats() const { return stats_; }

}  // namespace seamesh::tracking
