#include "seamesh/tracking/tracker.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <set>
#include <ctime>
#include <unordered_map>

#include <spdlog/spdlog.h>

#include "seamesh/core/error.h"
#include "seamesh/core/timer.h"
#include "seamesh/tracking/depth_alignment.h"
#include "seamesh/tracking/frame.h"
#include "seamesh/tracking/local_mapping.h"
#include "seamesh/tracking/map.h"
#include "seamesh/tracking/matcher.h"
#include "seamesh/tracking/optimizer.h"
#include "seamesh/tracking/place_recognition.h"
#include "seamesh/tracking/relocalisation.h"

namespace seamesh {

using namespace tracking;

namespace {
// ORB-SLAM2's tracking thresholds (Tracking.cc), with its values unless a
// comment says otherwise. Counts are matches or inliers of one frame.
// Matches from the last frame for the motion model (ORB-SLAM2's 20).
constexpr int kMinMotionModelMatches = 20;
// The motion model's second, wider search window (ORB-SLAM2's 2 th).
constexpr double kWideSearchFactor = 2.0;
// Matches with a keyframe to try its pose (reference keyframe, relocalisation; ORB-SLAM2's 15).
constexpr int kMinReferenceKfMatches = 15;
// Map matches left after pose optimisation for a frame to count as tracked (ORB-SLAM2's 10).
constexpr int kMinTrackedMapMatches = 10;
// Points made from depth: the nearest ones, at least this many (ORB-SLAM2's 100).
constexpr int kMinDepthPoints = 100;
// Frames after a relocalisation with no motion model and a coarse local search (ORB-SLAM2's 2).
constexpr int kRecentRelocFrames = 2;
// The local-map search window just after a relocalisation (ORB-SLAM2's 5).
constexpr double kRecentRelocSearchTh = 5.0;
// Depth alignment (ours): grid nodes every 4 px of the depth image, and every
// 4th node of the last frame's grid in each direction as the model (up to
// 40 x 30 nodes at 640x480): enough pairs to fix six degrees of freedom.
constexpr int kDepthGridStep = 4;
constexpr int kDepthModelStride = 4;
// Best covisibles added per local keyframe (ORB-SLAM2's 10).
constexpr int kLocalKfCovisibles = 10;
// Local keyframes at most (ORB-SLAM2's 80).
constexpr size_t kMaxLocalKeyframes = 80;
// PnP RANSAC iterations in relocalisation (ours; ORB-SLAM2's PnPsolver runs up to 300).
constexpr int kRelocRansacIterations = 200;
// PnP RANSAC reprojection threshold, px (ours).
constexpr float kRelocRansacPx = 4.0f;
// PnP RANSAC confidence (ORB-SLAM2's 0.99).
constexpr double kRelocRansacConfidence = 0.99;
// PnP RANSAC inliers to go on with a candidate (ORB-SLAM2's 10).
constexpr int kRelocMinRansacInliers = 10;
// Covisibles of a candidate whose points are projected for more matches (ours).
constexpr int kRelocCovisibles = 10;
// The window for those points: search_local_points scales th by 2.5 or 4 by
// viewing angle, so 10 / 3 is about ORB-SLAM2's 10 px window.
constexpr double kRelocSearchTh = 10.0 / 3.0;
// A keyframe is needed when fewer close points than this are tracked (ORB-SLAM2's 100).
constexpr int kNewKfMaxCloseTracked = 100;
// ... and more close keypoints than this are not (ORB-SLAM2's 70).
constexpr int kNewKfMinCloseUntracked = 70;
// TrackingOptions::kf_ref_ratio while the map has one keyframe (ORB-SLAM2's 0.4).
constexpr double kFirstKfRefRatio = 0.4;
// Fewer inliers than this share of the reference keyframe's tracked points ask for a keyframe (ORB-SLAM2's 0.25).
constexpr double kNewKfWeakRatio = 0.25;
// A keyframe needs more inliers than this (ORB-SLAM2's 15).
constexpr int kNewKfMinInliers = 15;
// Real-time mode: while local mapping is busy, a keyframe only when fewer than this wait (ORB-SLAM2's 3).
constexpr int kMaxQueuedKeyframes = 3;
}  // namespace

const char* to_string(TrackingState s) {
  switch (s) {
    case TrackingState::kNotInitialized: return "NOT_INITIALIZED";
    case TrackingState::kOk: return "OK";
    case TrackingState::kRecentlyLost: return "RECENTLY_LOST";
    case TrackingState::kLost: return "LOST";
  }
  return "?";
}

struct Tracker::Impl {
  TrackingOptions opt;
  bool realtime;
  OrbExtractor orb;
  std::shared_ptr<FrameCamera> cam;
  Map map;
  LocalMapper mapper;
  std::unique_ptr<Vocabulary> vocabulary;
  std::unique_ptr<LoopCloser> closer;  // null when loop closing is off

  Frame last;
  bool have_last = false;
  KeyFrame* ref_kf = nullptr;
  KeyFrame* last_kf = nullptr;
  long last_kf_frame = -1000000;
  long last_reloc_frame = -1000000;
  // The constant-velocity model: T_cur_last of the last two tracked frames,
  // and the time between them (s), so that a gap of dropped frames is
  // bridged by the motion over the true time, not over one frame.
  std::optional<Pose> velocity;
  double velocity_dt_s = 0;
  int lost_frames = 0;
  long frame_counter = 0;
  std::vector<KeyFrame*> local_kfs;
  std::vector<MapPointPtr> local_points;
  // Depth alignment (TrackingOptions::depth_align_sigma_m). Every frame's
  // model nodes are lifted (the next frame's model); the whole grid only on a
  // weak frame, from the depth image of the frame being tracked. The
  // constraint is ready only while the motion is known from the last frame.
  std::optional<DepthGridBuilder> grid_builder;
  DepthGrid cur_model, last_model, cur_grid;
  const cv::Mat* cur_depth = nullptr;
  const Pose* cur_T_depth_color = nullptr;
  DepthConstraint depth;
  bool depth_ready = false, depth_active = false;
  int depth_pairs = 0;

  struct Record {
    double stamp_s;
    KeyFrame* ref;
    Pose T_cam_ref;
  };
  std::vector<Record> records;
  bool finished = false;
  GlobalBaStats global_ba;

  Impl(const PinholeCamera& c, const TrackingOptions& o, bool rt)
      : opt(o), realtime(rt), orb(o.orb), mapper(map, o.local_mapping) {
    FrameCamera fc = FrameCamera::make(c, o.bf, o.th_depth * o.bf / c.fx(), orb.pyramid());
    fc.depth_edge_px = o.depth_edge_px;
    cam = std::make_shared<FrameCamera>(std::move(fc));
    if (opt.depth_align_sigma_m > 0) {
      grid_builder.emplace(c, kDepthGridStep);
      depth.camera = &cam->camera;
      depth.sigma_m = opt.depth_align_sigma_m;
    }
    if (opt.loop.enabled) {
      const std::string path = opt.vocabulary.empty() ? default_vocabulary_path() : opt.vocabulary;
      if (path.empty()) {
        spdlog::warn("loop closing is off: no ORB vocabulary was found (set Tracking.vocabulary, or "
                     "Tracking.loop_closing: 0 to silence this)");
      } else {
        vocabulary = std::make_unique<Vocabulary>(Vocabulary::load(path));
        closer = std::make_unique<LoopCloser>(map, mapper, *vocabulary, *cam, opt.loop);
      }
    }
    if (realtime) {
      if (closer) {
        closer->start(opt.background);
        mapper.on_processed = [this](KeyFrame* kf) { closer->enqueue(kf); };
      }
      mapper.start();
    }
  }
  void stop_threads() {
    mapper.stop();
    if (closer) closer->stop();
  }

  bool initialize(Frame& cur, TrackResult& res, const Pose& T_cam_world = Pose::Identity());
  // The velocity's motion over (stamp - last.stamp) as a multiple of the
  // motion it measured: 1 at the recorded rate with no drop, 2 across one
  // dropped frame. 1 when either interval is not positive (bad stamps).
  double motion_scale(double stamp_s) const {
    const double dt = nominal_interval(stamp_s - last.stamp_s);
    if (!(velocity_dt_s > 1e-6) || !(dt > 1e-6)) return 1.0;
    return std::clamp(dt / velocity_dt_s, 0.1, 10.0);
  }
  // A time between two frames as a whole number of frame periods when the
  // rate is known (Camera.fps): recorded stamps jitter (TUM's do), the
  // sensor's period does not. Otherwise the stamps' difference.
  double nominal_interval(double dt) const {
    if (!(opt.fps > 0) || !(dt > 0)) return dt;
    return std::max(1.0, std::round(dt * opt.fps)) / opt.fps;
  }
  // Starts a new map segment from cur (see TrackingOptions::reinit_after_lost_frames).
  bool reinitialise(Frame& cur, TrackResult& res);
  void update_last_frame();
  bool track_motion_model(Frame& cur);
  bool track_reference_keyframe(Frame& cur);
  bool relocalise(Frame& cur, std::string& reason);
  // Tries the `k` best-ranked of `kfs` in turn (PnP RANSAC, pose
  // optimisation, more matches from the candidate's neighbourhood). Returns
  // the verified keyframe (cur then holds pose and matches) or null; sets
  // best_inliers and, if not null, the ranking (keyframe ids, scores).
  KeyFrame* relocalise_in(Frame& cur, const std::vector<KeyFrame*>& kfs, int k, int& best_inliers,
                          std::vector<std::pair<int, double>>* ranked_out);
  bool track_local_map(Frame& cur, int& inliers);
  bool need_keyframe(const Frame& cur, int inliers);
  bool revisits_mapped_place(const Frame& cur) const;
  KeyFrame* create_keyframe(Frame& cur);
  int discard_outliers(Frame& cur);
  int count_map_matches(const Frame& cur) const;
  // The pose optimisation's options, with the depth constraint when it is active.
  PoseOptimizationOptions pose_options() const {
    PoseOptimizationOptions po;
    if (depth_active) po.depth = &depth;
    return po;
  }
};

namespace {
// Keypoint indices with depth, nearest first.
std::vector<int> by_depth(const Features& f) {
  std::vector<int> idx;
  for (size_t i = 0; i < f.size(); ++i)
    if (f.depth_m[i] > 0) idx.push_back(static_cast<int>(i));
  std::sort(idx.begin(), idx.end(), [&](int a, int b) { return f.depth_m[a] < f.depth_m[b]; });
  return idx;
}
}  // namespace

bool Tracker::Impl::initialize(Frame& cur, TrackResult& res, const Pose& T_cam_world) {
  const auto idx = by_depth(cur.features);
  if (static_cast<int>(idx.size()) < opt.min_init_features) {
    res.reason = "not enough keypoints with depth to initialise (" + std::to_string(idx.size()) + " < " +
                 std::to_string(opt.min_init_features) + ")";
    return false;
  }
  cur.T_cam_world = T_cam_world;
  KeyFrame* kf = map.add_keyframe(cur);
  for (int i : idx) {
    MapPointPtr mp = map.add_point(kf->unproject_world(i), kf);
    Map::add_observation(mp, kf, i);
    mp->update_descriptor();
    mp->update_normal_and_depth();
    cur.points[i] = mp;
  }
  ref_kf = last_kf = kf;
  last_kf_frame = cur.id;
  res.new_keyframe = true;
  res.keyframe_id = kf->id;
  res.matches = res.inliers = static_cast<int>(idx.size());
  return true;
}

void Tracker::Impl::update_last_frame() {
  // Follow BA: the last frame's pose through its reference keyframe.
  const Record& r = records.back();
  if (r.ref) last.T_cam_world = r.T_cam_ref * r.ref->resolved_T_cam_world();
  for (auto& mp : last.points) {
    if (mp && mp->bad && mp->replaced) {
      MapPointPtr m = mp->replaced;
      while (m->bad && m->replaced) m = m->replaced;
      mp = m->bad ? nullptr : m;
    } else if (mp && mp->bad) {
      mp = nullptr;
    }
  }
  // Temporary visual-odometry points from the last frame's depth (ORB-SLAM2's
  // UpdateLastFrame): the nearest keypoints without a map point, at least kMinDepthPoints.
  int n = 0;
  for (int i : by_depth(last.features)) {
    const bool mapped = last.points[i] && last.points[i]->in_map && !last.points[i]->observations.empty();
    if (!mapped) {
      auto mp = std::make_shared<MapPoint>(-1, last.unproject_world(i), nullptr, -1);
      mp->in_map = false;
      mp->descriptor = last.features.descriptors.row(i).clone();
      last.points[i] = mp;
      last.outlier[i] = 0;
    }
    ++n;
    if (last.features.depth_m[i] > cam->th_depth_m && n > kMinDepthPoints) break;
  }
}

int Tracker::Impl::discard_outliers(Frame& cur) { return drop_outliers(cur); }

int Tracker::Impl::count_map_matches(const Frame& cur) const {
  int n = 0;
  for (size_t i = 0; i < cur.size(); ++i)
    if (cur.points[i] && !cur.outlier[i] && cur.points[i]->in_map && !cur.points[i]->bad) ++n;
  return n;
}

bool Tracker::Impl::track_motion_model(Frame& cur) {
  cur.T_cam_world = pose_power(*velocity, motion_scale(cur.stamp_s)) * last.T_cam_world;
  std::fill(cur.points.begin(), cur.points.end(), nullptr);
  int n = search_from_last_frame(cur, last, opt.search_th_last);
  if (n < kMinMotionModelMatches) {
    std::fill(cur.points.begin(), cur.points.end(), nullptr);
    n = search_from_last_frame(cur, last, kWideSearchFactor * opt.search_th_last);
  }
  if (n < kMinMotionModelMatches) return false;
  optimize_pose(cur);
  return discard_outliers(cur) >= kMinTrackedMapMatches;
}

bool Tracker::Impl::track_reference_keyframe(Frame& cur) {
  std::fill(cur.points.begin(), cur.points.end(), nullptr);
  if (!ref_kf || ref_kf->bad) return false;
  const int n = search_keyframe(*ref_kf, cur);
  if (n < kMinReferenceKfMatches) return false;
  cur.T_cam_world = last.T_cam_world;
  optimize_pose(cur);
  return discard_outliers(cur) >= kMinTrackedMapMatches;
}

bool Tracker::Impl::reinitialise(Frame& cur, TrackResult& res) {
  // Checked before a segment is started, so that frames without enough
  // depth (a black or blank view) do not each open an empty segment.
  const auto idx = by_depth(cur.features);
  if (static_cast<int>(idx.size()) < opt.min_init_features) {
    res.reason += "; no new map: " + std::to_string(idx.size()) + " keypoints with depth < " +
                  std::to_string(opt.min_init_features);
    return false;
  }
  const int lost = lost_frames;
  const int id = map.start_new_map();
  // At the last tracked pose: the file stays continuous (the true motion
  // during the gap is unknown).
  if (!initialize(cur, res, have_last ? last.T_cam_world : Pose::Identity())) return false;
  have_last = false;  // no motion model across the gap
  velocity.reset();
  res.reason = "new map " + std::to_string(id) + " after " + std::to_string(lost) + " lost frames";
  return true;
}

bool Tracker::Impl::relocalise(Frame& cur, std::string& reason) {
  std::vector<KeyFrame*> kfs;
  for (KeyFrame* k : map.keyframes())
    if (k->map_id == map.current_map_id()) kfs.push_back(k);
  int best_inliers = 0;
  if (KeyFrame* kf = relocalise_in(cur, kfs, opt.reloc_candidates, best_inliers, nullptr)) {
    last_reloc_frame = cur.id;
    ref_kf = kf;
    return true;
  }
  reason = "relocalisation failed: " + std::to_string(std::min<size_t>(kfs.size(), opt.reloc_candidates)) +
           " candidate keyframes, best " + std::to_string(best_inliers) + " inliers";
  return false;
}

KeyFrame* Tracker::Impl::relocalise_in(Frame& cur, const std::vector<KeyFrame*>& kfs, int k, int& best_inliers,
                                       std::vector<std::pair<int, double>>* ranked_out) {
  std::vector<std::pair<int, double>> ranked;  // index into kfs, score
  if (closer && opt.place_ranking == "bow") {
    // The bag of words ranks the keyframes the loop closer has indexed;
    // thumbnails fill in the ones it has not reached yet (real-time mode).
    BowVector bow;
    vocabulary->transform(cur.features.descriptors, bow);
    std::unordered_map<int, int> index_of;
    for (size_t i = 0; i < kfs.size(); ++i) index_of[kfs[i]->id] = static_cast<int>(i);
    for (const auto& c : closer->database().query(bow, [&](int id) { return index_of.count(id) > 0; }, 0.0, 0.0, k))
      ranked.emplace_back(index_of.at(c.keyframe_id), c.score);
  }
  if (static_cast<int>(ranked.size()) < k) {
    std::vector<cv::Mat> thumbs;
    for (KeyFrame* c : kfs) thumbs.push_back(c->gray_small);
    for (const auto& [ki, score] : rank_places(cur.gray_small, thumbs, k)) {
      if (static_cast<int>(ranked.size()) >= k) break;
      if (std::none_of(ranked.begin(), ranked.end(), [&](const auto& r) { return r.first == ki; }))
        ranked.emplace_back(ki, score);
    }
  }
  if (ranked_out)
    for (const auto& [ki, score] : ranked) ranked_out->emplace_back(kfs[ki]->id, score);
  const cv::Mat K = [&] {
    cv::Mat m;
    cv::eigen2cv(cam->camera.K(), m);
    return m;
  }();
  LocaliseOptions lo;
  lo.min_matches = kMinReferenceKfMatches;
  lo.ransac_iterations = kRelocRansacIterations;
  lo.ransac_px = kRelocRansacPx;
  lo.ransac_confidence = kRelocRansacConfidence;
  lo.min_ransac_inliers = kRelocMinRansacInliers;
  lo.min_optimised_inliers = kMinTrackedMapMatches;
  lo.covisibles = kRelocCovisibles;
  lo.search_th = kRelocSearchTh;
  lo.target_inliers = opt.min_inliers_after_reloc;
  lo.seed = static_cast<int>(cur.id);
  best_inliers = 0;
  for (const auto& [ki, score] : ranked) {
    KeyFrame* kf = kfs[ki];
    const int good = localise_against(cur, *kf, K, lo);
    best_inliers = std::max(best_inliers, good);
    if (good >= opt.min_inliers_after_reloc) return kf;
  }
  std::fill(cur.points.begin(), cur.points.end(), nullptr);
  return nullptr;
}

bool Tracker::Impl::track_local_map(Frame& cur, int& inliers) {
  // Local keyframes: those sharing points with the frame, plus their best
  // covisibles. Membership is the keyframe's and the point's mark of this
  // frame (tree and hash sets cost more than the search itself).
  local_kfs.clear();
  for (size_t i = 0; i < cur.size(); ++i) {
    const MapPointPtr& mp = cur.points[i];
    if (!mp || mp->bad || !mp->in_map) continue;
    for (const auto& [kf, idx] : mp->observations) {
      if (kf->bad) continue;
      if (kf->local_map_mark != cur.id) {
        kf->local_map_mark = cur.id;
        kf->local_map_shared = 0;
        local_kfs.push_back(kf);
      }
      ++kf->local_map_shared;
    }
  }
  KeyFrame* best = nullptr;
  for (KeyFrame* kf : local_kfs)
    if (!best || kf->local_map_shared > best->local_map_shared ||
        (kf->local_map_shared == best->local_map_shared && kf->id > best->id))
      best = kf;
  std::sort(local_kfs.begin(), local_kfs.end(), [](KeyFrame* a, KeyFrame* b) { return a->id < b->id; });
  const size_t direct = local_kfs.size();
  for (size_t i = 0; i < direct && local_kfs.size() < kMaxLocalKeyframes; ++i)
    for (KeyFrame* c : local_kfs[i]->best_covisibles(kLocalKfCovisibles))
      if (c->local_map_mark != cur.id) {
        c->local_map_mark = cur.id;
        local_kfs.push_back(c);
      }
  if (best) ref_kf = best;
  // Local points.
  for (size_t i = 0; i < cur.size(); ++i)
    if (cur.points[i]) {
      cur.points[i]->last_seen_frame = cur.id;
      if (cur.points[i]->in_map) ++cur.points[i]->n_visible;
    }
  local_points.clear();
  for (KeyFrame* kf : local_kfs)
    for (const auto& mp : kf->points)
      if (mp && !mp->bad && mp->last_seen_frame != cur.id && mp->local_map_mark != cur.id) {
        mp->local_map_mark = cur.id;
        local_points.push_back(mp);
      }
  const double th = cur.id - last_reloc_frame < kRecentRelocFrames ? kRecentRelocSearchTh : opt.search_th_local;
  search_local_points(cur, local_points, th);
  const int orb_inliers = optimize_pose(cur);
  // Weak tracking: the reprojections and the depth together, from the reprojections' pose.
  if (depth_ready && orb_inliers < opt.depth_align_below_inliers) {
    cur_grid = grid_builder->build(*cur_depth, cur_T_depth_color);
    set_model(depth, last_model, last.T_cam_world, kDepthModelStride);
    depth.frame = &cur_grid;
    depth_active = true;
    optimize_pose(cur, pose_options(), &depth_pairs);
  }
  inliers = 0;
  for (size_t i = 0; i < cur.size(); ++i) {
    const MapPointPtr& mp = cur.points[i];
    if (!mp) continue;
    if (!cur.outlier[i]) {
      if (mp->in_map) {
        ++mp->n_found;
        if (!mp->observations.empty()) ++inliers;
      }
    } else {
      cur.points[i] = nullptr;
      cur.outlier[i] = 0;
    }
  }
  if (cur.id - last_reloc_frame < opt.max_keyframe_gap && inliers < opt.min_inliers_after_reloc) return false;
  // ORB-SLAM2 asks for 30 inliers with every sensor. Ours are RGB-D inliers
  // nearly all with depth, three residuals each (u, v and the virtual right
  // u), left after four chi2-gated rounds: 20 hold a pose well, and a bound
  // of 30 loses frames in motion blur that 20 keeps (docs/results.md).
  return inliers >= opt.min_inliers;
}

bool Tracker::Impl::need_keyframe(const Frame& cur, int inliers) {
  const int n_kfs = static_cast<int>(map.num_keyframes());
  if (cur.id - last_reloc_frame < opt.max_keyframe_gap && n_kfs > opt.max_keyframe_gap) return false;
  // ORB-SLAM2 asks for 2 (or 3) observations counting a stereo/RGB-D one
  // twice; ours count keyframes, and nearly all are RGB-D: 1 (or 2) keyframes.
  const int min_obs = n_kfs <= 2 ? 1 : 2;
  const int ref_matches = ref_kf ? ref_kf->count_tracked_points(min_obs) : 0;
  const bool idle = !realtime || mapper.idle();
  int tracked_close = 0, untracked_close = 0;
  for (size_t i = 0; i < cur.size(); ++i) {
    const double d = cur.features.depth_m[i];
    if (d <= 0 || d >= cam->th_depth_m) continue;
    if (cur.points[i] && cur.points[i]->in_map && !cur.outlier[i]) ++tracked_close;
    else ++untracked_close;
  }
  const bool need_close = tracked_close < kNewKfMaxCloseTracked && untracked_close > kNewKfMinCloseUntracked;
  const double th_ref_ratio = n_kfs < 2 ? kFirstKfRefRatio : opt.kf_ref_ratio;
  const bool c1a = cur.id >= last_kf_frame + opt.max_keyframe_gap;
  const bool c1b = cur.id >= last_kf_frame + opt.min_keyframe_gap && idle;
  const bool c1c = inliers < kNewKfWeakRatio * ref_matches || need_close;
  const bool c2 = (inliers < th_ref_ratio * ref_matches || need_close) && inliers > kNewKfMinInliers;
  if (!((c1a || c1b || c1c) && c2)) return false;
  if (!c1c && revisits_mapped_place(cur)) return false;
  if (idle) return true;
  mapper.request_abort_ba();
  return mapper.queued() < kMaxQueuedKeyframes;
}

// Whether a keyframe of the local map, made long enough ago that this is a
// revisit and not the recent path, already sees the place from nearly here
// (TrackingOptions::revisit_keyframe_*).
bool Tracker::Impl::revisits_mapped_place(const Frame& cur) const {
  if (!(opt.revisit_keyframe_distance_m > 0)) return false;
  // Optical axes in the world: the third row of R_cam_world.
  const Eigen::Vector3d c = cur.camera_center(), axis = cur.T_cam_world.linear().row(2).transpose();
  const double cos_max = std::cos(opt.revisit_keyframe_angle_deg * M_PI / 180.0);
  for (const KeyFrame* k : local_kfs) {
    if (k->bad || k->stamp_s > cur.stamp_s - opt.revisit_after_s) continue;
    if ((k->camera_center() - c).norm() <= opt.revisit_keyframe_distance_m &&
        k->T_cam_world().linear().row(2).transpose().dot(axis) >= cos_max)
      return true;
  }
  return false;
}

KeyFrame* Tracker::Impl::create_keyframe(Frame& cur) {
  KeyFrame* kf = map.add_keyframe(cur);
  for (size_t i = 0; i < cur.size(); ++i) {
    const MapPointPtr& mp = cur.points[i];
    if (mp && mp->in_map && !mp->bad && !cur.outlier[i] && !mp->observations.count(kf)) Map::add_observation(mp, kf, static_cast<int>(i));
  }
  // New points from depth: the nearest keypoints without a map point, and all
  // the close ones (ORB-SLAM2's stereo/RGB-D keyframe creation).
  int n = 0;
  for (int i : by_depth(cur.features)) {
    const bool mapped = kf->points[i] != nullptr;
    if (!mapped) {
      MapPointPtr mp = map.add_point(kf->unproject_world(i), kf);
      Map::add_observation(mp, kf, i);
      mp->update_descriptor();
      mp->update_normal_and_depth();
      cur.points[i] = mp;
    }
    ++n;
    if (cur.features.depth_m[i] > cam->th_depth_m && n > kMinDepthPoints) break;
  }
  ref_kf = last_kf = kf;
  last_kf_frame = cur.id;
  return kf;
}

Tracker::Tracker(const PinholeCamera& camera, const TrackingOptions& options, bool realtime) {
  options.check();
  impl_ = std::make_unique<Impl>(camera, options, realtime);
}

Tracker::~Tracker() {
  if (impl_) impl_->stop_threads();
}

void Tracker::shutdown() {
  if (!impl_ || impl_->finished) return;
  impl_->stop_threads();
  impl_->finished = true;
  if (impl_->opt.global_ba_iterations > 0) {
    GlobalBaOptions o;
    o.iterations_robust = o.iterations_refine = impl_->opt.global_ba_iterations;
    impl_->global_ba = global_bundle_adjustment(impl_->map, o);
  }
}

tracking::GlobalBaStats Tracker::global_ba_stats() const { return impl_->global_ba; }

std::vector<tracking::LoopEvent> Tracker::loop_events() const {
  return impl_->closer ? impl_->closer->events() : std::vector<tracking::LoopEvent>{};
}

size_t Tracker::num_loop_events() const { return impl_->closer ? impl_->closer->num_events() : 0; }

const tracking::FrameGate& Tracker::frame_gate() const { return impl_->map.frame_gate; }

size_t Tracker::num_loop_global_bas_done() const {
  return impl_->closer ? impl_->closer->num_global_bas_done() : 0;
}

bool Tracker::loop_closing_active() const { return impl_->closer != nullptr; }

tracking::LoopClosingStats Tracker::loop_closing_stats() const {
  return impl_->closer ? impl_->closer->stats() : tracking::LoopClosingStats{};
}

RelocalisationProbe Tracker::probe_relocalisation(const RgbdFrame& frame, double exclude_within_s, int candidates) {
  Impl& m = *impl_;
  RelocalisationProbe out;
  // No motion is known for a lost frame: no rolling-shutter correction either.
  Frame cur = make_frame(m.frame_counter++, frame.stamp_s, frame.color, frame.depth_m, m.orb, m.cam, frame.name(),
                         nullptr);
  std::lock_guard<std::mutex> lock(m.map.mutex);
  std::vector<KeyFrame*> kfs;
  for (KeyFrame* k : m.map.keyframes())
    if (k->map_id == m.map.current_map_id() && std::abs(k->stamp_s - frame.stamp_s) > exclude_within_s) kfs.push_back(k);
  KeyFrame* kf = m.relocalise_in(cur, kfs, std::max(1, candidates), out.inliers, &out.ranked);
  if (kf) {
    out.keyframe_id = kf->id;
    out.T_world_cam = cur.T_cam_world.inverse();
  }
  return out;
}

TrackResult Tracker::track(const RgbdFrame& frame) {
  Impl& m = *impl_;
  // Background solves beside the tracker (real-time mode) pause while it is inside this frame.
  struct InFrame {
    FrameGate& gate;
    InFrame(FrameGate& g, long id) : gate(g) { gate.enter(id); }
    ~InFrame() { gate.leave(); }
  } in_frame(m.map.frame_gate, m.frame_counter);
  Stopwatch sw;
  CpuStopwatch cpu;
  const double core_wait0 = this_thread_core_wait_ms();
  TrackResult res;
  const std::string name = frame.name();
  // Camera motion during the capture, from the constant-velocity model (none
  // before the motion is known).
  Pose T_depth_color = Pose::Identity();
  CaptureMotion motion;
  bool have_motion = false;
  if (state_ == TrackingState::kOk && m.velocity && m.have_last) {
    const double frame_dt = m.nominal_interval(frame.stamp_s - m.last.stamp_s);
    const double v_dt = m.velocity_dt_s;
    if (frame_dt > 1e-4 && frame_dt < 1.0 && v_dt > 1e-4) {
      const Eigen::AngleAxisd aa(m.velocity->linear());  // V = T_cur_last, over v_dt
      motion.rotation_rate = aa.axis() * (aa.angle() / v_dt);
      motion.line_s = m.opt.rolling_shutter_line_s;
      have_motion = motion.line_s != 0;
      const double dt = frame.depth_stamp_s - frame.stamp_s;
      if (m.opt.depth_time_correction && std::abs(dt) > 1e-4 && std::abs(dt) < 2 * frame_dt) {
        T_depth_color = pose_power(*m.velocity, dt / v_dt);
        motion.T_depth_color = &T_depth_color;
        have_motion = true;
      }
    }
  }
  Frame cur = make_frame(m.frame_counter++, frame.stamp_s, frame.color, frame.depth_m, m.orb, m.cam, name,
                         have_motion ? &motion : nullptr);
  res.features = static_cast<int>(cur.size());
  if (m.grid_builder) {
    m.cur_model = m.grid_builder->build(frame.depth_m, motion.T_depth_color, kDepthModelStride);
    m.cur_depth = &frame.depth_m;
    m.cur_T_depth_color = motion.T_depth_color;
  }
  res.orb_ms = sw.elapsed_ms();
  KeyFrame* new_kf = nullptr;
  {
    Stopwatch wait;
    std::unique_lock<std::mutex> lock = m.map.lock_for_tracking();
    res.map_wait_ms = wait.elapsed_ms();
    bool ok = false, reinitialised = false;
    std::string note;  // kept on an OK frame (a new map segment)
    m.depth_ready = m.depth_active = false;
    m.depth_pairs = 0;
    if (state_ == TrackingState::kNotInitialized) {
      ok = m.initialize(cur, res);
      if (ok) {
        new_kf = m.map.keyframe(res.keyframe_id);
        res.method = "initialisation";
      }
    } else {
      if (state_ == TrackingState::kOk) {
        m.update_last_frame();
        // The last frame's surface, where it is this frame's predecessor.
        m.depth_ready = m.grid_builder && m.velocity && !m.last_model.empty() && !m.cur_model.empty();
        if (m.velocity && cur.id - m.last_reloc_frame >= kRecentRelocFrames) ok = m.track_motion_model(cur);
        if (ok) res.method = "motion_model";
        if (!ok) ok = m.track_reference_keyframe(cur);
        if (ok && res.method.empty()) res.method = "reference_keyframe";
        if (!ok) res.reason = "motion model and reference keyframe both failed";
      }
      if (!ok && state_ != TrackingState::kOk) {
        ok = m.relocalise(cur, res.reason);
        if (ok) res.method = "relocalisation";
      }
      if (!ok && state_ != TrackingState::kOk && m.opt.reinit_after_lost_frames > 0 &&
          m.lost_frames >= m.opt.reinit_after_lost_frames && m.reinitialise(cur, res)) {
        new_kf = m.map.keyframe(res.keyframe_id);
        note = res.reason;
        res.method = "new_map";
        reinitialised = true;
        ok = true;
      }
      if (!ok && state_ == TrackingState::kOk) {
        // Lost this very frame: try relocalising at once.
        std::string why;
        ok = m.relocalise(cur, why);
        if (ok) res.method = "relocalisation";
        else res.reason += "; " + why;
      }
      if (!reinitialised) res.matches = ok ? m.count_map_matches(cur) : 0;
      int inliers = reinitialised ? res.inliers : 0;
      if (ok && !reinitialised) {
        ok = m.track_local_map(cur, inliers);
        if (!ok) res.reason = "too few local-map inliers (" + std::to_string(inliers) + ")";
      }
      if (ok && !reinitialised && m.opt.rolling_shutter_line_s != 0 && m.have_last && m.opt.rolling_shutter_refine) {
        // The motion model only predicted the rotation rate; the tracked pose
        // measures it. Correct the keypoints with the measured rate and refine
        // the pose once more, so the keyframe made from this frame carries
        // the better observations into the map.
        const double frame_dt = m.nominal_interval(cur.stamp_s - m.last.stamp_s);
        if (frame_dt > 1e-4 && frame_dt < 1.0) {
          const Eigen::AngleAxisd aa(cur.T_cam_world.linear() * m.last.T_cam_world.linear().transpose());
          recorrect_rolling_shutter(cur, aa.axis() * (aa.angle() / frame_dt), m.opt.rolling_shutter_line_s);
          const Pose before = cur.T_cam_world;
          PoseOptimizationOptions po = m.pose_options();
          po.rounds = 2;  // starts at the converged pose: one robust pass and one to re-classify
          const int n = optimize_pose(cur, po);
          if (n >= m.opt.min_inliers) {
            inliers = m.discard_outliers(cur);
          } else {
            cur.T_cam_world = before;
            std::fill(cur.outlier.begin(), cur.outlier.end(), 0);
          }
        }
      }
      res.inliers = inliers;
      res.depth_pairs = m.depth_pairs;
      if (ok && !reinitialised && m.need_keyframe(cur, inliers)) {
        new_kf = m.create_keyframe(cur);
        res.new_keyframe = true;
        res.keyframe_id = new_kf->id;
      }
    }
    if (ok) {
      if (m.have_last && state_ == TrackingState::kOk) {
        m.velocity = cur.T_cam_world * m.last.T_cam_world.inverse();
        m.velocity_dt_s = m.nominal_interval(cur.stamp_s - m.last.stamp_s);
      } else {
        m.velocity.reset();
      }
      state_ = TrackingState::kOk;
      m.lost_frames = 0;
      res.reason = note;
      res.T_world_cam = cur.T_cam_world.inverse();
      cur.has_pose = true;
      KeyFrame* ref = m.ref_kf;
      m.records.push_back({cur.stamp_s, ref, cur.T_cam_world * ref->resolved_T_cam_world().inverse()});
      m.last = std::move(cur);
      m.have_last = true;
      std::swap(m.last_model, m.cur_model);
    } else if (state_ != TrackingState::kNotInitialized) {
      ++m.lost_frames;
      m.velocity.reset();
      state_ = m.lost_frames <= m.opt.recently_lost_frames ? TrackingState::kRecentlyLost : TrackingState::kLost;
    }
    if (!ok) res.method.clear();
    res.state = ok ? TrackingState::kOk : state_;
    res.reference_keyframe_id = m.ref_kf ? m.ref_kf->id : -1;
    res.map_id = m.map.current_map_id();
  }
  res.track_ms = sw.elapsed_ms();
  res.track_cpu_ms = cpu.elapsed_ms();
  res.core_wait_ms = this_thread_core_wait_ms() - core_wait0;
  cpu.reset();
  if (new_kf) {
    if (m.realtime) {
      m.mapper.enqueue(new_kf);
    } else {
      Stopwatch lm;
      m.mapper.process(new_kf);
      res.local_mapping_ms = lm.elapsed_ms();
      res.local_mapping_cpu_ms = cpu.elapsed_ms();
      if (m.closer) {
        Stopwatch lc;
        m.closer->process(new_kf);
        res.loop_closing_ms = lc.elapsed_ms();
      }
    }
  }
  return res;
}

std::map<int, Pose> Tracker::keyframe_poses() const {
  std::lock_guard<std::mutex> lock(impl_->map.mutex);
  std::map<int, Pose> out;
  for (KeyFrame* kf : impl_->map.all_keyframes()) out[kf->id] = kf->resolved_T_cam_world().inverse();
  return out;
}

Trajectory Tracker::keyframe_trajectory() const {
  std::lock_guard<std::mutex> lock(impl_->map.mutex);
  Trajectory t;
  for (KeyFrame* kf : impl_->map.all_keyframes()) t.push_back({kf->stamp_s, kf->resolved_T_cam_world().inverse()});
  for (auto& p : t) p.T_world_cam.translation().array() += 0.0;  // no "-0" in files
  return t;
}

Trajectory Tracker::trajectory() const {
  std::lock_guard<std::mutex> lock(impl_->map.mutex);
  Trajectory t;
  for (const auto& r : impl_->records) t.push_back({r.stamp_s, (r.T_cam_ref * r.ref->resolved_T_cam_world()).inverse()});
  for (auto& p : t) p.T_world_cam.translation().array() += 0.0;  // no "-0" in files
  return t;
}

std::optional<KeyframeInfo> Tracker::keyframe(int id) const {
  std::lock_guard<std::mutex> lock(impl_->map.mutex);
  KeyFrame* kf = impl_->map.keyframe(id);
  if (!kf) return std::nullopt;
  KeyframeInfo info;
  info.id = kf->id;
  info.frame_index = kf->frame_id;
  info.stamp_s = kf->stamp_s;
  info.T_world_kf = kf->resolved_T_cam_world().inverse();
  info.culled = kf->bad;
  info.map_id = kf->map_id;
  for (const auto& mp : kf->points)
    if (mp && !mp->bad) info.points_world.push_back(mp->p_world);
  return info;
}

tracking::LocalMappingStats Tracker::local_mapping_totals() const { return impl_->mapper.totals(); }

int Tracker::num_keyframes() const {
  std::lock_guard<std::mutex> lock(impl_->map.mutex);
  return static_cast<int>(impl_->map.num_keyframes());
}

size_t Tracker::num_map_points() const {
  std::lock_guard<std::mutex> lock(impl_->map.mutex);
  return impl_->map.num_points();
}

void Tracker::check_invariants() const {
  std::lock_guard<std::mutex> lock(impl_->map.mutex);
  const Map& map = impl_->map;
  auto fail = [](const std::string& s) { throw Error("tracking map invariant violated: " + s); };
  for (const auto& [id, mp] : map.points()) {
    if (mp->bad) fail("bad point " + std::to_string(id) + " still in the map");
    if (mp->observations.empty()) fail("point " + std::to_string(id) + " has no observation");
    for (const auto& [kf, idx] : mp->observations) {
      if (kf->bad) fail("point " + std::to_string(id) + " observed by culled keyframe " + std::to_string(kf->id));
      if (idx < 0 || idx >= static_cast<int>(kf->points.size()) || kf->points[idx] != mp)
        fail("point " + std::to_string(id) + " not in slot " + std::to_string(idx) + " of keyframe " + std::to_string(kf->id));
    }
  }
  for (KeyFrame* kf : map.keyframes()) {
    for (size_t i = 0; i < kf->points.size(); ++i) {
      const auto& mp = kf->points[i];
      if (!mp) continue;
      if (mp->bad) fail("keyframe " + std::to_string(kf->id) + " holds a bad point");
      auto it = mp->observations.find(kf);
      if (it == mp->observations.end() || it->second != static_cast<int>(i))
        fail("keyframe " + std::to_string(kf->id) + " slot " + std::to_string(i) + " not observed back");
    }
    for (const auto& [o, w] : kf->connections) {
      auto it = o->connections.find(kf);
      if (it == o->connections.end() || it->second != w)
        fail("covisibility " + std::to_string(kf->id) + "-" + std::to_string(o->id) + " not symmetric");
    }
  }
}

}  // namespace seamesh
