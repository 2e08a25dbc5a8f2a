#include "seamesh/tracking/loop_closing.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core/eigen.hpp>
#include <optional>
#include <set>
#include <spdlog/spdlog.h>
#include <unordered_map>
#include <unordered_set>

#include "seamesh/core/error.h"
#include "seamesh/core/thread_priority.h"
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

// Map points snapshot per slice of the essential graph's points.
constexpr int kSnapshotSlicePoints = 1000;

// The map points that follow the essential graph's nodes (through their
// reference keyframe, or its live parent): snapshot on the lock in slices
// (add), their new position, normal and distance range computed off the lock
// (solve), written back in one slice (apply). A point whose observers are
// not all nodes, or that the tracker changed since the snapshot, is moved
// and recomputed on the lock instead. Either way the values are those of
// moving the point and calling update_normal_and_depth() after every pose
// is set.
class PointFollowers {
 public:
  long first_new_point_id = 0;  // points from this id on were made after the snapshot started

  // Room for `points` points with `observations` observations in all (so
  // that no slice copies a grown vector).
  void reserve(size_t points, size_t observations) {
    entries_.reserve(points);
    obs_.reserve(observations);
  }
  // Snapshots up to max_points points with ids in [from_id, end_id); returns the id to go on from.
  long add(const Map& map, const std::vector<int>& node_of, long from_id, long end_id, int max_points) {
    auto node_at = [&](const KeyFrame* k) { return k && k->id < static_cast<int>(node_of.size()) ? node_of[k->id] : -1; };
    auto it = map.points().lower_bound(from_id);
    for (int n = 0; it != map.points().end() && it->first < end_id && n < max_points; ++it, ++n) {
      const MapPointPtr& mp = it->second;
      if (mp->bad || !mp->ref_kf) continue;
      const KeyFrame* r = mp->ref_kf;
      while (r && r->bad && r->parent) r = r->parent;
      if (!r || r->bad) continue;
      const int node = node_at(r);
      if (node < 0) continue;
      Entry e;
      e.mp = mp;
      e.ref = mp->ref_kf;
      e.pyramid = &mp->ref_kf->cam->pyramid;
      e.node = node;
      e.p = mp->p_world;
      e.n_obs = mp->observations.size();
      e.obs_begin = static_cast<int>(obs_.size());
      for (const auto& [k, idx] : mp->observations) {
        if (k->bad) continue;
        const int kn = node_at(k);
        if (kn < 0) {
          e.exact = false;
          break;
        }
        obs_.push_back(kn);
        if (k == mp->ref_kf) {
          e.ref_node = kn;
          e.ref_level = k->features.octave[idx];
        }
      }
      e.exact = e.exact && e.ref_node >= 0;
      e.obs_end = static_cast<int>(obs_.size());
      entries_.push_back(std::move(e));
    }
    return it == map.points().end() || it->first >= end_id ? end_id : it->first;
  }

  // Off the lock: motion[i] (x -> M x) and centre[i] (camera centre after the move) per node.
  void solve(const std::vector<Pose>& motion, const std::vector<Eigen::Vector3d>& centre) {
    std::vector<Eigen::Vector3d> c;
    for (Entry& e : entries_) {
      if (!e.exact) continue;
      e.p = motion[e.node] * e.p;
      c.clear();
      for (int i = e.obs_begin; i < e.obs_end; ++i) c.push_back(centre[obs_[i]]);
      e.exact = MapPoint::normal_and_depth(e.p, c.data(), c.size(), centre[e.ref_node], e.ref_level, *e.pyramid, e.normal,
                                           e.min_distance, e.max_distance);
    }
  }

  // On the lock, after every keyframe's pose is set: moved_by holds each moved keyframe's motion.
  void apply(const Map& map, const std::vector<char>& node_live,
             const std::unordered_map<const KeyFrame*, Pose>& moved_by) {
    for (Entry& e : entries_) {
      MapPoint& mp = *e.mp;
      if (mp.bad || !node_live[e.node]) continue;
      if (e.exact && mp.ref_kf == e.ref && mp.observations.size() == e.n_obs) {
        mp.p_world = e.p;
        mp.normal = e.normal;
        mp.min_distance = e.min_distance;
        mp.max_distance = e.max_distance;
      } else {
        follow(mp, moved_by);
      }
    }
    for (auto it = map.points().lower_bound(first_new_point_id); it != map.points().end(); ++it)
      if (!it->second->bad) follow(*it->second, moved_by);
  }

 private:
  static void follow(MapPoint& mp, const std::unordered_map<const KeyFrame*, Pose>& moved_by) {
    const KeyFrame* r = mp.ref_kf;
    while (r && r->bad && r->parent) r = r->parent;
    auto it = r ? moved_by.find(r) : moved_by.end();
    if (it == moved_by.end()) return;
    mp.p_world = it->second * mp.p_world;
    mp.update_normal_and_depth();
  }
  struct Entry {
    MapPointPtr mp;
    const KeyFrame* ref = nullptr;  // mp->ref_kf at the snapshot
    const ScalePyramid* pyramid = nullptr;
    int node = -1, ref_node = -1, ref_level = 0;
    size_t n_obs = 0;
    int obs_begin = 0, obs_end = 0;  // its observers' nodes in obs_
    bool exact = true;               // every observer a node: computed off the lock
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero();
    double min_distance = 0, max_distance = 0;
  };
  std::vector<Entry> entries_;
  std::vector<int> obs_;
};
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
  if (map_.num_keyframes_in_map(kf->map_id) < opt_.min_keyframes_between || (last_closure_kf_ >= 0 && kf->id - last_closure_kf_ < opt_.min_keyframes_between)) {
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
  const double correction_m = (T_new.inverse().translation() - kf->camera_center()).norm();
  return correction_m <= max_correction_m(map_, *kf, *match, opt_.max_drift, opt_.max_drift_floor_m);
}

double max_correction_m(const Map& map, const KeyFrame& kf, const KeyFrame& match, double max_drift, double floor_m) {
  // The path flown between the two keyframes, through every keyframe made in
  // between (culled ones too: they keep their place on the path), from the
  // cumulative path of each (KeyFrame::path_m). A merge adds the old
  // segment's path from the match to its end, the new one's from its origin,
  // and the gap between the two at the speed flown before it.
  if (match.map_id == kf.map_id) return max_drift * std::max(0.0, kf.path_m - match.path_m) + floor_m;
  const std::vector<int>& old_ids = map.keyframes_of_map(match.map_id);
  const std::vector<int>& new_ids = map.keyframes_of_map(kf.map_id);
  if (old_ids.empty() || new_ids.empty()) return 0;
  const KeyFrame* old_last = map.keyframe(old_ids.back());
  const KeyFrame* new_first = map.keyframe(new_ids.front());
  const double path_m = std::max(0.0, old_last->path_m - match.path_m) + (kf.path_m - new_first->path_m);
  // Speed over the old segment's last keyframes (up to 10).
  const KeyFrame* from = map.keyframe(old_ids[old_ids.size() - std::min<size_t>(old_ids.size(), 10)]);
  double speed = 0;
  if (old_last->stamp_s > from->stamp_s) speed = (old_last->path_m - from->path_m) / (old_last->stamp_s - from->stamp_s);
  // The motion over the gap is unknown: allowed in full at that speed.
  const double gap_m = speed * std::max(0.0, new_first->stamp_s - old_last->stamp_s);
  return max_drift * path_m + gap_m + floor_m;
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
  // The map mutex is held in slices (SlicedMapLock): the tracker gets in
  // between them. Each slice leaves the map consistent: the rigid move of
  // the group is one slice, each keyframe's fusion another.
  SlicedMapLock hold(map_);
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
    for (int id : map_.keyframes_of_map(kf->map_id)) group.push_back(map_.keyframe(id));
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
    map_.merge_map(ev.map_from, match->map_id);
  } else {
    for (KeyFrame* g : group)
      for (const auto& mp : g->points)
        if (mp && !mp->bad && moved.insert(mp.get()).second) mp->p_world = C * mp->p_world;
  }
  for (MapPoint* mp : moved) mp->update_normal_and_depth();
  ev.keyframes_moved = static_cast<int>(old_pose.size());
  // Keyframes after this one are the tracker's, made between the slices
  // below against the corrected window: in the frame after the correction.
  const int last_kf_before_move = map_.max_keyframe_id();
  // Connections before the fusion: what is new afterwards is the loop.
  std::map<KeyFrame*, std::set<KeyFrame*>, KeyFrameLess> before;
  std::vector<KeyFrame*> local{kf};
  for (const auto& [c, w] : kf->connections)
    if (!c->bad) local.push_back(c);
  for (KeyFrame* g : local)
    for (const auto& [c, w] : g->connections) before[g].insert(c);
  hold.next_slice("the rigid move of the covisible window");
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
  // Fuse the loop side's points into the corrected neighbourhood, one keyframe a slice.
  std::vector<MapPointPtr> loop_points;
  {
    std::set<MapPoint*> uniq;
    std::vector<KeyFrame*> around = match->best_covisibles(kLoopCovisibles);
    around.push_back(match);
    for (KeyFrame* a : around)
      for (const auto& mp : a->points)
        if (mp && !mp->bad && uniq.insert(mp.get()).second) loop_points.push_back(mp);
  }
  const char* slice = "the verified matches";
  for (KeyFrame* g : local) {
    hold.next_slice(slice);
    slice = "the fusion of one keyframe";
    if (!g->bad) ev.points_fused += fuse_points(map_, g, loop_points, kFuseTh);
  }
  hold.next_slice("the fusion of one keyframe");
  for (KeyFrame* g : local) Map::update_connections(g);
  Map::update_connections(match);
  kf->loop_edges.insert(match);
  match->loop_edges.insert(kf);
  // The essential graph of the target segment.
  for (KeyFrame* k : map_.keyframes())
    if (k->map_id == target_map) nodes.push_back(k);
  // Node index by keyframe id (-1: not a node); keyframes made after this are the tracker's, made meanwhile.
  const int last_graph_kf = map_.max_keyframe_id();
  std::vector<int> node_of(last_graph_kf + 1, -1);
  for (size_t i = 0; i < nodes.size(); ++i) node_of[nodes[i]->id] = static_cast<int>(i);
  std::unordered_map<const KeyFrame*, int> index;
  for (size_t i = 0; i < nodes.size(); ++i) index[nodes[i]] = static_cast<int>(i);
  snap.resize(nodes.size());
  fixed.assign(nodes.size(), 0);
  for (size_t i = 0; i < nodes.size(); ++i) snap[i] = nodes[i]->T_cam_world();
  fixed[0] = 1;  // the segment's gauge
  fixed[index[match]] = 1;
  // Odometry-side edges are measured with the poses before the correction
  // (they hold the drift-free local shape); loop edges with the corrected
  // ones. A keyframe the tracker made after the rigid move is taken back to
  // the frame before it (T_old = T C, as the moved window's).
  auto measured = [&](const KeyFrame* k) {
    auto it = old_pose.find(k);
    if (it != old_pose.end()) return it->second;
    return k->id > last_kf_before_move ? Pose(k->T_cam_world() * C) : k->T_cam_world();
  };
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
  // A merge: the keyframes of the segment that moved (and the tracker's,
  // made after the move, which joined it). No odometry edge joins them to the
  // other segment: the two were never tracked one after the other (a lost
  // stretch lies between them), and such an edge, measured with the poses
  // before the move, would pull the new segment's origin onto the old one's end.
  auto moved_side = [&](const KeyFrame* k) { return old_pose.count(k) > 0 || k->id > last_kf_before_move; };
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
    if (parent) add(k, parent, false);
    else if (!merge || moved_side(k) == moved_side(nodes[i - 1])) add(k, nodes[i - 1], false);
    for (const auto& [c, w] : k->connections) {
      if (c->bad || !index.count(c)) continue;
      const bool loop = is_loop_pair(k, c);
      if (loop || w >= opt_.strong_covisibility) add(k, c, loop);
    }
    for (KeyFrame* c : k->loop_edges)
      if (!c->bad && index.count(c)) add(k, c, c == match && k == kf);
  }
  // The points that follow the nodes, snapshot in slices (local mapping is
  // paused and the tracker moves no point; what it adds meanwhile is checked
  // when the solution is applied).
  PointFollowers followers;
  followers.first_new_point_id = map_.points().empty() ? 0 : map_.points().rbegin()->first + 1;
  {
    size_t slots = 0;  // every keypoint slot of the nodes: a bound on the observations
    for (const KeyFrame* k : nodes) slots += k->points.size();
    followers.reserve(map_.num_points(), slots);
  }
  for (long next = 0; next < followers.first_new_point_id;) {
    hold.next_slice(next == 0 ? "the loop edges and the essential graph" : "the snapshot of the points");
    next = followers.add(map_, node_of, next, followers.first_new_point_id, kSnapshotSlicePoints);
  }
  hold.unlock("the snapshot of the points");
  std::vector<Pose> solved = snap;
  std::vector<Pose> motion(nodes.size());
  std::vector<Eigen::Vector3d> centre(nodes.size());
  auto off_the_lock = [&] {
    optimize_pose_graph(solved, fixed, edges, opt_.pose_graph_iterations);
    // Each node's world-frame motion x -> M x, and what its points become.
    for (size_t i = 0; i < nodes.size(); ++i) {
      motion[i] = solved[i].inverse() * snap[i];
      centre[i] = solved[i].inverse().translation();
    }
    followers.solve(motion, centre);
  };
  // Beside a real-time tracker, at the lowest priority: the cores go to tracking first.
  if (thread_.joinable()) run_at_lowest_priority(off_the_lock);
  else off_the_lock();
  hold.lock();
  std::unordered_map<const KeyFrame*, Pose> moved_by;  // every keyframe moved, with its motion
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i]->bad) continue;
    moved_by[nodes[i]] = motion[i];
    nodes[i]->set_pose(solved[i]);
  }
  // Keyframes the tracker made meanwhile (real-time mode) follow the newest node.
  const Pose M_new = moved_by.count(kf) ? moved_by[kf] : Pose::Identity();
  for (int id = last_graph_kf + 1; id <= map_.max_keyframe_id(); ++id) {
    KeyFrame* k = map_.keyframe(id);
    if (k->bad || k->map_id != target_map) continue;
    k->set_pose(k->T_cam_world() * M_new.inverse());
    moved_by[k] = M_new;
  }
  std::vector<char> node_live(nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) node_live[i] = !nodes[i]->bad;
  followers.apply(map_, node_live, moved_by);
  last_closure_kf_ = kf->id;
  consistent_groups_.clear();
  hold.unlock("the correction's write-back");
  ev.longest_lock_ms = hold.longest_slice_ms();
  const char* longest = hold.longest_slice();
  double longest_cpu_ms = hold.longest_slice_cpu_ms();
  local_mapper_.resume();
  ev.time_ms = t0_ms + sw.elapsed_ms();
  ev.corrected_frame_id = map_.frame_gate.frame();
  // Published now, at the correction; the global BA's figures are filled in when it ends.
  size_t slot;
  {
    std::lock_guard<std::mutex> lock(events_mutex_);
    slot = events_.size();
    events_.push_back(ev);
  }
  if (opt_.global_ba) {
    GlobalBaOptions go;
    go.iterations_robust = go.iterations_refine = opt_.global_ba_iterations;
    go.map_id = target_map;
    go.unlocked = thread_.joinable();
    go.pause_writers = [this] { local_mapper_.pause(); };
    go.resume_writers = [this] { local_mapper_.resume(); };
    go.yield_to = &map_.frame_gate;
    Stopwatch gw;
    const GlobalBaStats gs = global_bundle_adjustment(map_, go);
    ev.global_ba_ms = gw.elapsed_ms();
    longest_cpu_ms = std::max(longest_cpu_ms, gs.longest_lock_cpu_ms);
    if (gs.longest_lock_ms > ev.longest_lock_ms) {
      ev.longest_lock_ms = gs.longest_lock_ms;
      longest = gs.longest_lock_slice;
    }
  }
  ev.global_ba_done = true;
  ev.global_ba_frame_id = map_.frame_gate.frame();
  spdlog::info("loop closing: {} at frame {} against frame {} ({:.2f} m, {:.1f} deg, {:.0f} ms, global BA {:.0f} ms); it "
               "held the map lock at most {:.1f} ms at a stretch ({}; at most {:.1f} ms of CPU time in one stretch)",
               ev.kind, ev.frame_id, ev.matched_frame_id, ev.correction_m, ev.correction_deg, ev.time_ms, ev.global_ba_ms,
               ev.longest_lock_ms, longest, longest_cpu_ms);
  std::lock_guard<std::mutex> lock(events_mutex_);
  events_[slot] = ev;
  ++global_bas_done_;
}

void LoopCloser::start(BackgroundPriority priority) {
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = std::thread([this, priority] {
    name_this_thread("sm-loopclose");
    // kNice: at the caller's priority.
    if (!make_this_thread_background(priority, 0)) spdlog::debug("could not lower a background thread's priority");
    run();
  });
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

size_t LoopCloser::num_global_bas_done() const {
  std::lock_guard<std::mutex> lock(events_mutex_);
  return global_bas_done_;
}

LoopClosingStats LoopCloser::stats() const { return stats_; }

}  // namespace seamesh::tracking
