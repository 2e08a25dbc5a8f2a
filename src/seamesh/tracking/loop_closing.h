#pragma once
// Loop closing and map merging (ORB-SLAM2's LoopClosing, with ORB-SLAM3's
// merge of map segments), for the RGB-D case: the scale is known, so every
// correction is an SE(3).
//
// Per keyframe, after local mapping:
//  1. Place recognition: the keyframe's bag of words (vocabulary.h) is
//     queried against the keyframe database, leaving out its covisible
//     neighbourhood; a candidate must score at least as well as the
//     keyframe's worst covisible neighbour, and candidates are grouped by
//     covisibility (the group's summed score ranks them).
//  2. Consistency: a candidate group is kept only when groups that share a
//     keyframe with it were candidates for `consistency` consecutive
//     keyframes (a false match rarely repeats).
//  3. Verification: the keyframe is localised against the candidate as a lost
//     frame would be (PnP RANSAC on descriptor matches, pose optimisation on
//     the RGB-D residuals, more matches from the candidate's neighbourhood);
//     it needs `min_inliers` inliers.
//  4. Correction: the keyframe and its covisible neighbours move by the
//     correction, their points with them; duplicated points are fused, the
//     new covisibility makes loop edges; then the essential graph (spanning
//     tree, strong covisibility, loop edges) of the segment is optimised
//     (optimizer.h) and every point follows its reference keyframe.
//     A candidate of an older map segment merges the segments instead: the
//     whole active segment moves rigidly into the older one first.
//  5. Global BA (optional) over the corrected segment.
// Threads: in real-time mode this runs in its own thread fed by local
// mapping; the pose-graph and bundle-adjustment solves run on snapshots
// without the map mutex, and what needs it (the rigid move, the fusion, the
// graph, the snapshots, the write-backs) holds it in slices that let a
// waiting tracker in between them (SlicedMapLock), each slice leaving the
// map consistent; what follows from a solution (points' positions, normals
// and distance ranges) is computed off the lock and written back in one
// short slice. So the tracker goes on meanwhile, waiting at most one slice.
// The solves themselves run on a thread at the lowest priority, and the
// global BA pauses while the tracker is inside a frame (Map::frame_gate), so
// that it takes the tracker's idle time between frames, not its cores.
// Local mapping is paused during a correction and the global BA's set-up
// and write-back.
// Sequential mode: process() runs inline, deterministic.
#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "seamesh/core/thread_priority.h"
#include "seamesh/tracking/keyframe_database.h"
#include "seamesh/tracking/local_mapping.h"
#include "seamesh/tracking/map.h"
#include "seamesh/tracking/vocabulary.h"

namespace seamesh::tracking {

struct LoopClosingOptions {
  bool enabled = true;
  int consistency = 3;            // consecutive keyframes that must agree on a place
  int min_inliers = 60;           // pose inliers of the verified keyframe
  int min_keyframes_between = 10; // keyframes in the map before the first check, and after a closure
  int direct_levels_up = 2;       // the direct index's level (vocabulary.h)
  int pose_graph_iterations = 20;
  int strong_covisibility = 100;  // shared points for a covisibility edge of the essential graph
  bool global_ba = true;
  int global_ba_iterations = 10;
  // A loop is refused when it moves the keyframe further than this share of
  // the path flown since the matched keyframe, plus max_drift_floor_m: over
  // repeated structure (a uniform seabed) a verified match can be a copy of
  // the place metres away, a correction odometry cannot have drifted. For a
  // merge the path runs through both segments, and the gap between them is
  // allowed in full at the speed flown before it. 0: off.
  double max_drift = 0.05;
  double max_drift_floor_m = 0.05;
  void check() const;
};

// One closure, for the run's outputs.
struct LoopEvent {
  std::string kind;  // "loop" or "merge"
  int keyframe_id = -1, matched_keyframe_id = -1;
  // The tracker's frame counter (the pipeline names dataset frames): frame_id
  // is the keyframe's frame, where the loop was detected.
  long frame_id = -1, matched_frame_id = -1;
  // The frame the tracker was at (FrameGate::frame) when the correction was
  // written into the map (the event is published then: events()) and when
  // the global BA ended (global_ba_done; -1 before). In sequential mode all three are frame_id.
  long corrected_frame_id = -1, global_ba_frame_id = -1;
  bool global_ba_done = false;  // or there was none (LoopClosingOptions::global_ba off)
  double stamp_s = 0;
  int inliers = 0;
  double correction_m = 0, correction_deg = 0;  // how far the keyframe moved
  double time_ms = 0;                           // detection to the end of the pose-graph correction
  double global_ba_ms = 0;  // 0 until global_ba_done
  // The longest the correction and its global BA held the map mutex at a
  // stretch (it works in slices that let the tracker in): the most a frame
  // can have waited for them.
  double longest_lock_ms = 0;
  int map_from = 0, map_into = 0;               // merge: the segment that moved, the one it joined
  int keyframes_moved = 0, points_fused = 0;
};

struct LoopClosingStats {
  int keyframes = 0, queries = 0, candidates = 0, consistent = 0, verified = 0, rejected = 0;
  int implausible = 0;  // verified, but refused by LoopClosingOptions::max_drift
  double query_ms = 0, verify_ms = 0;  // summed
};

// The largest correction (m) a verified match of `kf` against `match` may
// make (LoopClosingOptions::max_drift, max_drift_floor_m): max_drift times the
// path flown between them, plus floor_m; for keyframes of two segments (a
// merge) plus the gap between the segments at the speed flown before it.
// O(1): reads KeyFrame::path_m and the segments' ends; 0 when either segment
// has no keyframe. Caller holds map.mutex.
double max_correction_m(const Map& map, const KeyFrame& kf, const KeyFrame& match, double max_drift, double floor_m);

class LoopCloser {
 public:
  // vocabulary must outlive the closer. Throws SettingsError when options do not check.
  LoopCloser(Map& map, LocalMapper& local_mapper, const Vocabulary& vocabulary, const FrameCamera& cam,
             const LoopClosingOptions& options);
  ~LoopCloser();

  // Sequential mode: every step on kf, inline.
  void process(KeyFrame* kf);
  // Real-time mode: the thread runs at `priority` (kIdle: SCHED_IDLE; kNice: the caller's).
  void start(BackgroundPriority priority = BackgroundPriority::kNice);
  void enqueue(KeyFrame* kf);
  void stop();  // finishes the queue and any correction, then joins
  bool idle() const;

  // Closures so far, in order, each from the moment its correction is in
  // the map (its global BA may still run: LoopEvent::global_ba_done). Thread-safe copy.
  std::vector<LoopEvent> events() const;
  size_t num_events() const;
  // Closures whose global BA has ended (or that had none).
  size_t num_global_bas_done() const;
  LoopClosingStats stats() const;
  KeyFrameDatabase& database() { return db_; }

 private:
  struct Candidate;
  void run();
  std::vector<KeyFrame*> detect(KeyFrame* kf);
  bool plausible(KeyFrame* kf, KeyFrame* match, const Pose& T_cam_world_corrected) const;
  void correct(KeyFrame* kf, KeyFrame* match, const Pose& T_cam_world_corrected, const std::vector<MapPointPtr>& matched,
               int inliers, double t0_ms);

  Map& map_;
  LocalMapper& local_mapper_;
  const Vocabulary& voc_;
  const FrameCamera& cam_;
  LoopClosingOptions opt_;
  KeyFrameDatabase db_;
  int last_closure_kf_ = -1;
  // Consistent groups of the previous keyframe: keyframe ids and the count.
  std::vector<std::pair<std::vector<int>, int>> consistent_groups_;
  mutable std::mutex events_mutex_;
  std::vector<LoopEvent> events_;
  size_t global_bas_done_ = 0;
  LoopClosingStats stats_;

  mutable std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<KeyFrame*> queue_;
  bool busy_ = false, stop_ = false;
  std::thread thread_;
};

}  // namespace seamesh::tracking
