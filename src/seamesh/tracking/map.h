#pragma once
// The map: map points, keyframes and their covisibility graph.
//
// Ownership: the Map owns keyframes and map points through shared_ptr. A
// culled keyframe is never destroyed while the tracker runs (frames and the
// trajectory refer to it); it drops its features and keeps its pose relative
// to a parent keyframe, so its pose (and the frames tracked against it) still
// follow the map when BA moves the parent. Observations map keyframe ->
// keypoint index with raw KeyFrame pointers, valid because keyframes live on.
// Thread safety: every access goes through Map::mutex (coarse lock held by
// the tracker during track() and by local mapping per step).
#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <set>
#include <vector>

#include "seamesh/core/pose.h"
#include "seamesh/core/timer.h"
#include "seamesh/tracking/frame.h"
#include "seamesh/tracking/vocabulary.h"

namespace seamesh::tracking {

class KeyFrame;

// Orders keyframes by id, so that every map keyed by keyframe iterates in the
// same order on every run (pointer order would make runs differ).
struct KeyFrameLess {
  inline bool operator()(const KeyFrame* a, const KeyFrame* b) const;  // defined after KeyFrame
};
using KeyFrameIndexMap = std::map<KeyFrame*, int, KeyFrameLess>;

class MapPoint {
 public:
  MapPoint(long id, const Eigen::Vector3d& p_world, KeyFrame* ref, int first_kf_id)
      : id(id), p_world(p_world), ref_kf(ref), first_kf_id(first_kf_id) {}
  long id;
  Eigen::Vector3d p_world;
  cv::Mat descriptor;            // 1 x 32, the most central of the observations
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // mean viewing direction
  double min_distance = 0, max_distance = 0;         // scale-invariance range, metres
  KeyFrameIndexMap observations;
  KeyFrame* ref_kf;
  int first_kf_id;
  int n_visible = 1, n_found = 1;
  long last_seen_frame = -1;  // tracker bookkeeping: frame that last matched it
  bool bad = false;
  bool in_map = true;  // false for the tracker's temporary visual-odometry points
  std::shared_ptr<MapPoint> replaced;  // set when fused into another point
  long fuse_mark = -1;  // local mapping's scratch: id of the keyframe whose fusion last collected it
  long local_map_mark = -1;  // the tracker's scratch: frame whose local map last collected it

  double found_ratio() const { return double(n_found) / n_visible; }
  // Predicted pyramid level at distance `dist` (ORB-SLAM's scale prediction).
  int predict_level(double dist, const ScalePyramid& pyr) const;
  // Recomputes descriptor (medoid by Hamming distance), normal and distance range.
  void update_descriptor();
  void update_normal_and_depth();
  // What update_normal_and_depth sets, computed from a snapshot instead of
  // the point (so that it can run without the map lock): p_world, the camera
  // centres of the live observers in observation order, and the reference
  // keyframe's centre and keypoint level. The same arithmetic, so the same
  // bits. False (outputs untouched) with no observer.
  static bool normal_and_depth(const Eigen::Vector3d& p_world, const Eigen::Vector3d* centres, size_t n_centres,
                               const Eigen::Vector3d& ref_centre, int ref_level, const ScalePyramid& pyr,
                               Eigen::Vector3d& normal, double& min_distance, double& max_distance);
};
using MapPointPtr = std::shared_ptr<MapPoint>;

class KeyFrame {
 public:
  KeyFrame(int id, const Frame& f);
  int id;
  long frame_id;
  double stamp_s;
  Features features;
  FeatureGrid grid;
  std::vector<MapPointPtr> points;
  std::shared_ptr<const FrameCamera> cam;
  cv::Mat gray_small;
  bool bad = false;
  // Map segment: a new one starts when tracking re-initialises after a
  // permanent loss (Map::start_new_map). Keyframes and points of different
  // segments share no observation; each segment's first keyframe is its
  // origin: never culled, always fixed in BA (the segment's gauge).
  int map_id = 0;
  bool map_origin = false;
  // Path flown from its segment's first keyframe (m): the previous keyframe's
  // plus the distance between their camera centres when it was added
  // (Map::add_keyframe; a merge continues it, Map::merge_map).
  double path_m = 0;
  // The tracker's scratch for its local map: the frame that last counted
  // this keyframe, and the frame's points it observes.
  long local_map_mark = -1;
  int local_map_shared = 0;

  Pose T_cam_world() const { return T_cam_world_; }
  void set_pose(const Pose& T_cam_world) { T_cam_world_ = T_cam_world; }
  Eigen::Vector3d camera_center() const { return T_cam_world_.inverse().translation(); }
  // Pose of a culled keyframe through its parent chain; the pose itself otherwise.
  Pose resolved_T_cam_world() const;

  // Covisibility: weight = shared map points.
  KeyFrameIndexMap connections;
  // Connected keyframes by weight, best first, at most n (n < 0: all).
  std::vector<KeyFrame*> best_covisibles(int n) const;
  KeyFrame* parent = nullptr;   // for culled keyframes: pose anchor
  Pose T_cam_parent = Pose::Identity();
  // Place recognition (loop_closing.h): the descriptors' bag of words and
  // direct index, set by the loop closer (empty before).
  BowVector bow;
  FeatureVector feature_vector;
  // Loop and merge edges of the essential graph, in both directions.
  std::set<KeyFrame*, KeyFrameLess> loop_edges;

  int count_tracked_points(int min_obs) const;
  bool project(const Eigen::Vector3d& p_world, Eigen::Vector2d& px, double& u_right, double& depth) const;
  Eigen::Vector3d unproject_world(int i) const;

 private:
  Pose T_cam_world_ = Pose::Identity();
};
using KeyFramePtr = std::shared_ptr<KeyFrame>;

// Inline: every lookup in a map keyed by keyframe calls it a few times.
inline bool KeyFrameLess::operator()(const KeyFrame* a, const KeyFrame* b) const { return a->id < b->id; }

// Whether the tracker is inside a frame (real-time mode). A background solve
// beside it (the loop closer's global BA) calls pass() between small steps of
// work, so that it runs in the tracker's idle time between frames instead of
// sharing the cores with it while a frame is tracked.
class FrameGate {
 public:
  // The tracker, at the start and the end of each frame (frame_id: its frame counter).
  void enter(long frame_id);
  void leave();
  // The last frame the tracker entered (-1 before the first).
  long frame() const { return frame_.load(std::memory_order_relaxed); }
  // A background solve, between two steps: returns at once while the tracker
  // is between frames; inside a frame, waits until the tracker leaves it, at
  // most max_wait_ms and once per frame (`seen` is the caller's: the frame it
  // last waited for), so a solve beside a tracker that is never idle still
  // goes on. Cheap on the fast path (one relaxed atomic load).
  void pass(long& seen, double max_wait_ms) const {
    if (inside_.load(std::memory_order_relaxed)) wait(seen, max_wait_ms);
  }
  // The longest background work waits for one frame (a frame runs about 10-40 ms).
  static constexpr double kMaxWaitMs = 100.0;

 private:
  void wait(long& seen, double max_wait_ms) const;
  std::atomic<bool> inside_{false};
  std::atomic<long> frame_{-1};
  mutable std::mutex mutex_;
  mutable std::condition_variable left_;
};

// Runs fn on a new thread at the lowest CPU priority (nice 19, or the
// caller's SCHED_IDLE) and on a heap arena of its own where the allocator
// allows it (use_own_heap_arena), and waits for it; rethrows what fn throws. For work
// off the map lock that must not take a core from the tracker (the loop
// closer's solves): the thread holding a lock must not run at that priority,
// or a waiting tracker waits for it.
void run_at_lowest_priority(const std::function<void()>& fn);

class Map {
 public:
  mutable std::mutex mutex;
  // The tracker's frames (real-time mode: background solves pause during them).
  FrameGate frame_gate;
  // The tracker's lock on `mutex`. Background jobs that hold it for long
  // (the loop closer's correction, its global BA) work in slices and call
  // yield() between them, which lets a waiting tracker in first.
  std::unique_lock<std::mutex> lock_for_tracking() const;
  // Between two slices of a job holding `lock` (on mutex): when the tracker
  // waits for the mutex, releases it until the tracker has it and takes it
  // again (the map may have changed meanwhile). Returns whether it did.
  bool yield(std::unique_lock<std::mutex>& lock) const;
  // Whether the tracker waits for mutex now (in lock_for_tracking).
  bool tracker_waiting() const { return tracker_waiting_.load() > 0; }

  KeyFrame* add_keyframe(const Frame& f);
  MapPointPtr add_point(const Eigen::Vector3d& p_world, KeyFrame* ref);
  // Adds/removes an observation in both directions.
  static void add_observation(const MapPointPtr& mp, KeyFrame* kf, int idx);
  static void erase_observation(const MapPointPtr& mp, KeyFrame* kf);
  // Marks the point bad, removes it from its keyframes and from the map.
  void erase_point(const MapPointPtr& mp);
  // Replaces `a` by `b` in every keyframe observing `a` (fusion of duplicates).
  void replace_point(const MapPointPtr& a, const MapPointPtr& b);
  // Recomputes kf's covisibility edges (weight >= 15, or the best one) in both directions.
  static void update_connections(KeyFrame* kf);
  // Culls a keyframe: detaches it from the graph and its points, anchors it to a parent.
  void cull_keyframe(KeyFrame* kf);

  std::vector<KeyFrame*> keyframes() const;  // live ones, by id
  std::vector<KeyFrame*> all_keyframes() const;  // culled ones too
  // Live keyframes of map segment `map_id` (0 for an unknown one). O(1).
  int num_keyframes_in_map(int map_id) const;
  // Ids of every keyframe of segment `map_id` (culled ones too), oldest first;
  // empty for an unknown one.
  const std::vector<int>& keyframes_of_map(int map_id) const;
  // A map merge: every keyframe of segment `from` joins segment `into` (none
  // is an origin any more), their path_m continued from into's newest
  // keyframe through the distance between the two segments' ends as the
  // poses stand now; the keyframes added next join `into` when `from` was
  // the active segment. Poses are not changed.
  void merge_map(int from, int into);
  size_t num_points() const { return points_.size(); }
  size_t num_keyframes() const { return live_; }
  KeyFrame* keyframe(int id) const;
  const std::map<long, MapPointPtr>& points() const { return points_; }
  int max_keyframe_id() const { return next_kf_id_ - 1; }
  // Starts a new map segment: the next keyframe added is its origin. Returns its id.
  int start_new_map() { return current_map_id_ = ++max_map_id_; }
  int current_map_id() const { return current_map_id_; }
  // A map merge (loop_closing.h) moved the active segment's keyframes into
  // segment `id`: the keyframes added next belong to it (none is its origin).
  void continue_map(int id) { current_map_id_ = origin_of_map_ = id; }

 private:
  // Per map segment (index = map id): its keyframes, oldest first, and how many are live.
  struct Segment {
    std::vector<int> keyframe_ids;
    int live = 0;
  };
  Segment& segment(int map_id);
  std::vector<KeyFramePtr> keyframes_;  // index = id
  std::vector<Segment> segments_;
  mutable std::atomic<int> tracker_waiting_{0};
  std::map<long, MapPointPtr> points_;
  int next_kf_id_ = 0;
  long next_point_id_ = 0;
  size_t live_ = 0;
  int current_map_id_ = 0;
  int max_map_id_ = 0;
  int origin_of_map_ = -1;  // the map id whose origin has been added
};

// Map::mutex held by a background job in slices, with Map::yield between
// them, and the longest slice recorded (the most a tracker that arrived
// during the job can have waited for the mutex, less its own slices).
class SlicedMapLock {
 public:
  explicit SlicedMapLock(const Map& map) : map_(map), lock_(map.mutex) {}
  // Ends the slice `what` (a static string naming it): a waiting tracker
  // goes first. The map may change.
  void next_slice(const char* what) {
    end_slice(what);
    map_.yield(lock_);
    slice_.reset();
    slice_cpu_.reset();
  }
  void unlock(const char* what) {
    end_slice(what);
    lock_.unlock();
  }
  void lock() {
    lock_.lock();
    slice_.reset();
    slice_cpu_.reset();
  }
  double longest_slice_ms() const { return longest_ms_; }
  const char* longest_slice() const { return longest_what_; }
  // The most CPU time of this thread in one slice: the wall time less the
  // waits for a core on a loaded machine.
  double longest_slice_cpu_ms() const { return longest_cpu_ms_; }

 private:
  void end_slice(const char* what) {
    const double ms = slice_.elapsed_ms();
    if (ms > longest_ms_) {
      longest_ms_ = ms;
      longest_what_ = what;
    }
    longest_cpu_ms_ = std::max(longest_cpu_ms_, slice_cpu_.elapsed_ms());
    slice_cpu_.reset();
  }
  const Map& map_;
  std::unique_lock<std::mutex> lock_;
  Stopwatch slice_;
  CpuStopwatch slice_cpu_;
  double longest_ms_ = 0, longest_cpu_ms_ = 0;
  const char* longest_what_ = "";
};

// Hamming distance of two 32-byte descriptors. Inline: the matchers call it
// millions of times per sequence (triangulation search, fusion, projection
// search). The tracking library is built with -mpopcnt where the build host
// has the instruction (CMake option SEAMESH_POPCNT), so each 64-bit word is
// one popcnt; otherwise __builtin_popcountll is a libgcc call per word.
inline int hamming(const uchar* a, const uchar* b) {
  int d = 0;
  for (int i = 0; i < 4; ++i) {
    uint64_t x, y;
    std::memcpy(&x, a + 8 * i, 8);
    std::memcpy(&y, b + 8 * i, 8);
    d += __builtin_popcountll(x ^ y);
  }
  return d;
}

}  // namespace seamesh::tracking
