#pragma once
// RGB-D visual SLAM front end in the manner of ORB-SLAM2: ORB features,
// tracking with a constant-velocity model (fallback: the reference keyframe),
// tracking of the local map, Ceres pose-only optimisation, keyframes, local
// mapping with local BA, and relocalisation against keyframes found by the
// thumbnail place index (place_recognition.h).
//
// Frames: the world frame is the first initialised frame's camera frame
// (x right, y down, z forward), metres. Poses returned are T_world_cam.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/option_table.h"
#include "seamesh/core/pose.h"
#include "seamesh/core/rgbd_frame.h"
#include "seamesh/core/settings.h"
#include "seamesh/core/thread_priority.h"
#include "seamesh/tracking/local_mapping.h"
#include "seamesh/tracking/loop_closing.h"
#include "seamesh/tracking/optimizer.h"
#include "seamesh/tracking/orb_extractor.h"

namespace seamesh::tracking {
class Map;
class LocalMapper;
struct Frame;
class KeyFrame;
}  // namespace seamesh::tracking

namespace seamesh {

// Keys and ranges of every field: tracking_options.cc (`seamesh settings`).
struct TrackingOptions {
  tracking::OrbOptions orb;
  double th_depth = 40.0;  // close points have depth < th_depth * bf / fx
  double bf = 40.0;        // virtual stereo baseline x fx, pixel-metres
  int depth_edge_px = 4;   // keypoints near an occlusion edge get no depth (frame.h lookup_depth)
  // The depth against the last frame's surface in the pose optimisation
  // (depth_alignment.h): a point-to-plane residual's sigma at 1 m; 0 = off.
  double depth_align_sigma_m = 0.01;
  int depth_align_below_inliers = 100;  // ... in frames with fewer ORB inliers than this
  int min_init_features = 300;
  int min_inliers = 20;
  int min_inliers_after_reloc = 50;
  int max_keyframe_gap = 30;
  int min_keyframe_gap = 0;
  double kf_ref_ratio = 0.75;
  // Revisits: no new keyframe where a keyframe made at least revisit_after_s
  // earlier already sees the place from within this distance and viewing
  // angle (and tracking is not weak), so that a survey flying over mapped
  // ground does not grow the map. Distance 0: off.
  double revisit_keyframe_distance_m = 0.1;
  double revisit_keyframe_angle_deg = 15.0;
  double revisit_after_s = 5.0;
  int recently_lost_frames = 30;
  int reloc_candidates = 8;
  // How relocalisation ranks keyframes: "bow" (the loop closer's keyframe
  // database, when loop closing runs) or "thumbnail" (place_recognition.h).
  std::string place_ranking = "bow";
  // After this many frames that neither tracked nor relocalised, the next
  // frame with enough depth starts a new map segment at the last tracked
  // pose (TrackResult.map_id and reason mark it); 0: never.
  int reinit_after_lost_frames = 60;
  double search_th_last = 7.0;
  double search_th_local = 3.0;
  tracking::LocalMappingOptions local_mapping;
  tracking::LoopClosingOptions loop;
  std::string vocabulary;  // empty: tracking::default_vocabulary_path()
  // The camera's nominal rate, Hz (0: unknown, the stamps time the motion
  // model) and rolling shutter, s per row: from Camera.* (core/camera_settings.h).
  double fps = 0.0;
  double rolling_shutter_line_s = 0.0;
  int global_ba_iterations = 10;
  // Read keypoint depth where the keypoint lies at the depth image's own
  // stamp (RgbdFrame.depth_stamp_s), predicted by the motion model.
  bool depth_time_correction = false;
  // With a rolling shutter: re-correct a tracked frame's keypoints with the
  // rotation rate its pose measures, and refine the pose.
  bool rolling_shutter_refine = true;
  // Real-time mode: the priority of the loop-closing thread and its solves
  // (not a key: the pipeline sets it from Pipeline.background_priority;
  // kNice keeps them at the tracker's, the global BA at nice 19).
  BackgroundPriority background = BackgroundPriority::kNice;
  // Throws SettingsError naming the key of a bad value.
  void check() const;
};

// The declaration of every tracking key.
const OptionTable<TrackingOptions>& tracking_option_table();

// Reads ORBextractor.*, ThDepth, Camera.bf, Tracking.* and the camera's
// timing (all optional, ranges checked). Throws SettingsError naming the key.
TrackingOptions read_tracking_options(const Settings& s);
// Whether `s` gives Camera.bf (a real stereo pair needs its own, not the default).
bool has_camera_bf(const Settings& s);
// Sets Camera.bf (px m).
void set_camera_bf(Settings* s, double bf);

enum class TrackingState { kNotInitialized, kOk, kRecentlyLost, kLost };
// "NOT_INITIALIZED", "OK", "RECENTLY_LOST", "LOST".
const char* to_string(TrackingState s);

struct TrackResult {
  TrackingState state = TrackingState::kNotInitialized;
  // Why the frame was not tracked; when OK empty, or a note on the frame
  // that started a new map segment ("new map 1 after 60 lost frames").
  std::string reason;
  std::optional<Pose> T_world_cam;    // set when state == kOk
  // How the pose was found (ORB-SLAM2's tracking paths): "motion_model",
  // "reference_keyframe", "relocalisation", "initialisation" or "new_map";
  // empty when not tracked.
  std::string method;
  bool new_keyframe = false;
  int keyframe_id = -1;               // the new keyframe's id, or -1
  int reference_keyframe_id = -1;
  int map_id = 0;                     // the active map segment (see TrackingOptions::reinit_after_lost_frames)
  int features = 0, matches = 0, inliers = 0;
  int depth_pairs = 0;  // point-to-plane pairs with the last frame's surface in the final pose optimisation
  double track_ms = 0;                // extraction + tracking (+ keyframe creation)
  double orb_ms = 0;                  // of which ORB extraction and frame set-up
  double map_wait_ms = 0;             // of which waiting for the map mutex (a background job held it)
  double core_wait_ms = 0;            // of which runnable, waiting for a core (this_thread_core_wait_ms)
  double local_mapping_ms = 0;        // sequential mode: local mapping of this frame's keyframe
  double loop_closing_ms = 0;         // sequential mode: loop detection (and any correction) of it
  // The same two, as CPU time of the calling thread (robust to a loaded machine).
  double track_cpu_ms = 0, local_mapping_cpu_ms = 0;
};

// What the mesh mapper may read of a keyframe (a snapshot, thread-safe).
struct KeyframeInfo {
  int id = -1;
  long frame_index = -1;
  double stamp_s = 0;
  Pose T_world_kf = Pose::Identity();
  bool culled = false;
  int map_id = 0;                             // map segment: poses of different segments are not aligned
  std::vector<Eigen::Vector3d> points_world;  // its map points (empty once culled)
};

// What Tracker::probe_relocalisation found for one frame.
struct RelocalisationProbe {
  std::vector<std::pair<int, double>> ranked;  // keyframe ids with thumbnail scores, best first
  std::optional<Pose> T_world_cam;             // set when a candidate was verified
  int keyframe_id = -1;                        // the verified candidate
  int inliers = 0;                             // pose inliers (the best candidate's when none verified)
};

class Tracker {
 public:
  // realtime: local mapping in its own thread; false: inline and deterministic.
  // Throws SettingsError when options do not check.
  Tracker(const PinholeCamera& camera, const TrackingOptions& options, bool realtime = false);
  ~Tracker();
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  // Tracks one frame: frame.color BGR8 (or grey), frame.depth_m CV_32F metres
  // NaN/0 = none, registered to colour. Never throws for a frame that merely
  // cannot be tracked (that is a state); throws seamesh::Error naming the frame
  // for an empty image or a size different from the camera's.
  TrackResult track(const RgbdFrame& frame);

  TrackingState state() const { return state_; }
  // T_world_kf of every keyframe made so far, culled ones included (they
  // follow their parent), by id. Thread-safe snapshot.
  std::map<int, Pose> keyframe_poses() const;
  Trajectory keyframe_trajectory() const;
  // Every tracked frame, expressed through its reference keyframe so that it
  // reflects the latest BA (ORB-SLAM's frame trajectory). Frames not tracked are absent.
  Trajectory trajectory() const;
  std::optional<KeyframeInfo> keyframe(int id) const;
  int num_keyframes() const;      // live (not culled)
  // Local mapping step times and counts summed over all keyframes.
  tracking::LocalMappingStats local_mapping_totals() const;
  size_t num_map_points() const;
  // Bookkeeping invariants (observations <-> keyframe slots, covisibility
  // symmetry, no bad point referenced). Throws seamesh::Error describing the
  // first violation. For tests.
  void check_invariants() const;
  // Ends the run: stops local mapping (finishing its queue), then runs the
  // final global BA (options.global_ba_iterations > 0), which also moves the
  // frames of trajectory() since they follow their reference keyframes.
  // Idempotent; track() must not be called afterwards. The destructor only
  // stops local mapping.
  void shutdown();
  // Diagnostic for benchmarks and tests: relocalises `frame` as a lost
  // tracker would (place ranking of the active segment's live keyframes,
  // `candidates` of them verified by PnP RANSAC and pose optimisation), but
  // leaves out keyframes stamped within exclude_within_s of the frame and
  // changes no tracking state. Call it with local mapping idle (sequential
  // mode, or after shutdown()); it updates map-point visibility counters only.
  RelocalisationProbe probe_relocalisation(const RgbdFrame& frame, double exclude_within_s, int candidates);
  // Loop closures and map merges so far (tracking::LoopEvent), in order,
  // each from the moment its correction is in the map (real-time mode: its
  // global BA may still run); empty when loop closing is off. Thread-safe.
  std::vector<tracking::LoopEvent> loop_events() const;
  size_t num_loop_events() const;
  // Of those, the ones whose global BA has ended (or that had none).
  size_t num_loop_global_bas_done() const;
  // Marks the tracker's frames, for background work that should not run beside one.
  const tracking::FrameGate& frame_gate() const;
  // Whether loop closing runs (on, and a vocabulary was found).
  bool loop_closing_active() const;
  tracking::LoopClosingStats loop_closing_stats() const;
  // Statistics of the final global BA (zeros before shutdown() or when off).
  tracking::GlobalBaStats global_ba_stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  TrackingState state_ = TrackingState::kNotInitialized;
};

}  // namespace seamesh
