#pragma once
// Local mapping: what happens to a new keyframe after the tracker made it.
// Steps (ORB-SLAM2's LocalMapping, in this order): covisibility update,
// culling of recent map points, triangulation of new points with the
// covisible keyframes, fusion of duplicates with the neighbours, local BA,
// redundant keyframe culling. Sequential mode: process() runs inline (tests,
// deterministic). Real-time mode: start() runs it in its own thread fed by a
// bounded queue.
#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "seamesh/tracking/map.h"
#include "seamesh/tracking/optimizer.h"

namespace seamesh::tracking {

struct LocalMappingOptions {
  // Keys Tracking.<field> and Tracking.ba_<field> (tracking_options.cc).
  int triangulation_neighbours = 10;
  int fusion_neighbours = 10;
  LocalBaOptions ba;
  double cull_ratio = 0.9;  // share of a keyframe's close points seen by >= 3 others
  bool cull_keyframes = true;
  // Throws SettingsError naming the key of a bad value.
  void check() const;
};

struct LocalMappingStats {
  int culled_points = 0, new_points = 0, fused = 0, culled_keyframes = 0;
  LocalBaStats ba;
  double prepare_ms = 0, cull_ms = 0, triangulate_ms = 0, fuse_ms = 0, ba_ms = 0, kf_cull_ms = 0;
  double total_ms = 0;
  int ba_runs = 0;  // in sums (totals()): keyframes processed, to average the ba counts
  void add(const LocalMappingStats& o);
};

class LocalMapper {
 public:
  LocalMapper(Map& map, const LocalMappingOptions& options);
  ~LocalMapper();
  // Runs every step on kf (takes map.mutex per step). kf must be in the map.
  LocalMappingStats process(KeyFrame* kf);

  // Real-time mode.
  void start();
  void enqueue(KeyFrame* kf);
  bool idle() const;          // no keyframe queued or in progress
  size_t queued() const;
  void request_abort_ba() { abort_ba_ = true; }
  void stop();                // processes what is queued, then joins
  // Real-time mode: holds the thread before its next keyframe (asking a
  // running local BA to stop early) and returns once no keyframe is in
  // progress; keyframes queue meanwhile. The loop closer pauses local
  // mapping while it corrects poses, so that a BA solved on the old poses
  // does not write them back. Sequential mode: no-op.
  void pause();
  void resume();
  // Real-time mode: called on the mapping thread after each keyframe (the
  // loop closer's input). Set before start().
  std::function<void(KeyFrame*)> on_processed;
  double total_ms() const { return total_ms_; }
  // Sums over every keyframe processed (step times, counts).
  LocalMappingStats totals() const;

 private:
  void run();
  void cull_recent_points(KeyFrame* kf, LocalMappingStats& st);
  void triangulate(KeyFrame* kf, LocalMappingStats& st);
  void fuse(KeyFrame* kf, LocalMappingStats& st);
  void cull_keyframes(KeyFrame* kf, LocalMappingStats& st);

  Map& map_;
  LocalMappingOptions options_;
  std::vector<MapPointPtr> recent_;
  std::atomic<bool> abort_ba_{false};
  std::atomic<double> total_ms_{0};
  mutable std::mutex totals_mutex_;
  LocalMappingStats totals_;
  mutable std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<KeyFrame*> queue_;
  bool busy_ = false, stop_ = false, paused_ = false;
  std::condition_variable idle_cv_;
  std::thread thread_;
};

}  // namespace seamesh::tracking
