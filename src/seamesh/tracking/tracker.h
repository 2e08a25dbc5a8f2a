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
#include "seamesh/core/pose.h"
#include "seamesh/core/rgbd_frame.h"
#include "seamesh/core/settings.h"
#include "seamesh/tracking/local_mapping.h"
#include "seamesh/tracking/optimizer.h"
#include "seamesh/tracking/orb_extractor.h"

namespace seamesh::tracking {
class Map;
class LocalMapper;
struct Frame;
class KeyFrame;
}  // namespace seamesh::tracking

namespace seamesh {

struct TrackingOptions {
  tracking::OrbOptions orb;                 // ORBextractor.*
  double th_depth = 40.0;                   // ThDepth, in baselines: close points have depth < ThDepth * bf / fx
  double bf = 40.0;                         // Camera.bf, virtual stereo baseline x fx (pixel-metres)
  int min_init_features = 300;              // Tracking.min_init_features: keypoints with depth to start the map
  int min_inliers = 20;                     // Tracking.min_inliers: map inliers for a frame to count as tracked (see tracker.cc)
  int min_inliers_after_reloc = 50;         // Tracking.min_inliers_after_reloc
  int max_keyframe_gap = 30;                // Tracking.max_keyframe_gap: frames (ORB-SLAM's fps)
  int min_keyframe_gap = 0;                 // Tracking.min_keyframe_gap
  double kf_ref_ratio = 0.75;               // Tracking.kf_ref_ratio: new keyframe when tracked < ratio x reference's points
  int recently_lost_frames = 30;            // Tracking.recently_lost_frames: RECENTLY_LOST -> LOST after this many
  int reloc_candidates = 8;                 // Tracking.reloc_candidates: keyframes tried per relocalisation
  // Tracking.reinit_after_lost_frames: after this many consecutive frames that
  // neither tracked nor relocalised, the next frame with enough depth starts a
  // new map segment (a new keyframe from its depth, placed at the last tracked
  // pose so the trajectory stays continuous in the file; TrackResult.map_id
  // and reason mark it). Relocalisation then only searches the new segment.
  // 0: never (the run stays lost until relocalised). 60 frames = 2 s at 30 Hz,
  // twice Tracking.recently_lost_frames: a revisit within that time still
  // relocalises into the old map.
  int reinit_after_lost_frames = 60;
  double search_th_last = 7.0;              // Tracking.search_th_last: window (px at level 0) from the last frame
  double search_th_local = 3.0;             // Tracking.search_th_local: window factor for local map points
  tracking::LocalMappingOptions local_mapping;  // Tracking.triangulation_neighbours, fusion_neighbours, ba_*, ...
  // Camera.fps: the sensor's frame rate, Hz (0: unknown). The motion model
  // counts the frames between two tracked ones with it, so a gap of dropped
  // frames is bridged by the motion over the true time, robust to stamp
  // jitter; unknown, it uses the stamps' differences as they are.
  double fps = 0.0;
  // Tracking.global_ba_iterations: iterations of each stage (robust, refined) of
  // the global BA that shutdown() runs over all keyframes and points; 0: none.
  int global_ba_iterations = 10;
  // Tracking.depth_time_correction: read keypoint depth where the keypoint
  // lies at the depth image's own stamp (RgbdFrame.depth_stamp_s), predicted
  // by the motion model (see make_frame). Off by default: on tum_fr1_rpy_150
  // (colour-depth offsets 0-11 ms) it made BA residuals slightly worse
  // (mean inlier chi2 1.42 vs 1.36) and ATE no better, either sign, so the
  // stamps do not seem to give the exposure offset there.
  bool depth_time_correction = false;
  // Tracking.rolling_shutter_line_s: the colour camera's row-to-row exposure
  // delay, seconds (readout time / rows; 0: global shutter). Keypoints are
  // rotated to the middle row's instant with the motion model's rotation rate.
  // A sensor property: set it per camera. For the Kinect v1 of TUM fr1 the
  // bench estimates 3e-5 (14 ms readout): see tracking_bench.
  double rolling_shutter_line_s = 0.0;
  // Tracking.rolling_shutter_refine: once a frame is tracked, re-correct its
  // keypoints with the rotation rate its pose measures and refine the pose.
  bool rolling_shutter_refine = true;
  // Throws SettingsError naming the key of a bad value.
  void check() const;
};

// Reads ORBextractor.*, ThDepth, Camera.bf and Tracking.* (all optional with
// the defaults above, ranges checked). Throws SettingsError naming the key.
TrackingOptions read_tracking_options(const Settings& s);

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
  double track_ms = 0;                // extraction + tracking (+ keyframe creation)
  double orb_ms = 0;                  // of which ORB extraction and frame set-up
  double local_mapping_ms = 0;        // sequential mode: local mapping of this frame's keyframe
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
  // Statistics of the final global BA (zeros before shutdown() or when off).
  tracking::GlobalBaStats global_ba_stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  TrackingState state_ = TrackingState::kNotInitialized;
};

}  // namespace seamesh
