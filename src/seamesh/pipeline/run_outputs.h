#pragma once
// The files of a run's output folder that the pipeline writes itself
// (README "Outputs"): timings.csv, tracking.csv, summary.json, report.html
// and the preview images, from the frame records and the run's summary.
// The mesh files come from mapping/map_outputs.h, the trajectories from
// io/trajectory_io.h. Each writer throws IoError naming the file it could
// not write.
#include <string>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/settings.h"
#include "seamesh/eval/map_size.h"
#include "seamesh/io/dataset.h"
#include "seamesh/mapping/map_outputs.h"
#include "seamesh/mapping/mesh_mapper.h"
#include "seamesh/pipeline/pipeline.h"
#include "seamesh/report/report.h"
#include "seamesh/tracking/tracker.h"

namespace seamesh {

// Everything known about one frame once it has gone through the stages.
struct FrameRecord {
  int frame = -1;
  double stamp_s = 0;
  double enhance_ms = 0, track_ms = 0, local_mapping_ms = 0, map_ms = 0;
  // TrackResult's: the tracker thread's CPU time, its waits for the map mutex and for a core.
  double track_cpu_ms = 0, map_wait_ms = 0, core_wait_ms = 0;
  TrackingState state = TrackingState::kNotInitialized;
  std::string reason;
  std::string method;  // TrackResult::method
  int features = 0, matches = 0, inliers = 0, depth_pairs = 0;
  int keyframe_id = -1;
  bool processed = false;  // went through tracking (false: dropped before it)
  bool tracked = false, mapped = false;
  // Frame arrival (the player's release, or the load in sequential mode) to
  // the pose, ms; and the frames queued behind this one when enhancement
  // took it.
  double latency_ms = 0;
  int queue_depth = 0;
  // Why the frame, or its meshing, was dropped (kDrop*); empty: not dropped.
  std::string drop;
  double track_gain = 1.0;  // the tracker's luma map (TrackImageMaker): gain, then offset
  double track_lo = 0.0;
  double rss_mb = 0;  // the process's resident set once the frame was tracked (core/memory.h)
  // The pose as tracked, before later BA and loop corrections (trajectory_online.tum).
  Pose T_world_cam_online = Pose::Identity();
  // "loop" or "merge" on the frame whose tracking saw a closure applied; empty otherwise.
  std::string event;
  double total_ms() const { return enhance_ms + track_ms + local_mapping_ms + map_ms; }
};

// Copies what the tracker says of a frame into its record (state, reason,
// method, counts, times, the new keyframe), marks it processed and samples
// the resident set.
void record_track_result(const TrackResult& r, FrameRecord* rec);

// Why a frame was dropped. Before tracking: "forced" (Pipeline.drop_every)
// or "tracking_behind" (a newer frame arrived while it waited for
// enhancement and tracking). After tracking: "mapping_behind" (tracked, not meshed: the mesh
// stage was behind; keyframes are never dropped there).
inline constexpr const char* kDropForced = "forced";
inline constexpr const char* kDropTrackingBehind = "tracking_behind";
inline constexpr const char* kDropMappingBehind = "mapping_behind";

// timings.csv: a row for every frame that arrived, dropped ones included.
void write_timings_csv(const std::string& path, const std::vector<FrameRecord>& records);
// tracking.csv: a row for every frame tracking saw; track_image_mode is
// TrackImageMaker::mode().
void write_tracking_csv(const std::string& path, const std::vector<FrameRecord>& records,
                        const std::string& track_image_mode);

// The per-frame figures of `s` from the records: drop counts, and medians
// (and the p99 latency) over the processed frames (map time over the
// meshed ones, inliers and latency over the tracked ones; 0 for none).
void summarise_records(const std::vector<FrameRecord>& records, RunSummary* s);

// A preview render written for the report, and what it shows.
struct PreviewImage {
  std::string path;
  std::string caption;
};

// What a run's files say about where it ran and what it made, beside its summary.
struct RunContext {
  const Dataset* dataset = nullptr;
  PinholeCamera camera;
  PipelineOptions options;
  MapOutputPaths mesh;                    // the mesh files written (and their sizes)
  const MapSizeCounter* map_size = nullptr;  // the point-cloud and voxel comparison
  std::string settings_source;              // the settings file the run read ("<defaults>" if none)
  std::vector<PreviewImage> previews;       // summary.json's "previews" (file relative to the folder, caption)
};

// The ground truth in the estimate's world, for the plots and the viewer:
// aligned with whole poses over the ATE's pairs, which stays well posed when
// the camera mostly rotates (the ATE figure itself keeps evo's position-only
// rule); with too few pairs, the ATE's own alignment.
Trajectory ground_truth_in_estimate_world(const Trajectory& estimate, const Trajectory& gt, const AteResult& ate);

// summary.json (see README "Outputs").
void write_summary_json(const std::string& path, const RunSummary& s, const RunContext& c);

// report.html: the summary, timings, trajectories (ground truth aligned to
// the estimate, may be empty), features, map size and ATE rows (the run's
// own first, then compare_ate).
void write_run_report(const std::string& path, const RunSummary& s, const RunContext& c, const Settings& settings,
                      const std::vector<FrameRecord>& records, const Trajectory& estimate,
                      const Trajectory& gt_aligned, const FeatureCounts& features,
                      const std::vector<AteRow>& compare_ate, const std::vector<PreviewImage>& previews);

// Two preview renders of the enhanced-texture mesh under out_dir, each with
// `trajectory` (or, when empty, the keyframes) drawn, a scale bar and a label:
// previews/preview_0.png from the first keyframe's orientation set back to
// frame the mesh (an oblique orbit without keyframes), previews/preview_1.png
// from above, framed to the mesh. None for an empty mesh. Returns what it wrote.
std::vector<PreviewImage> write_previews(const std::string& out_dir, const MeshMapper& mapper, int width, int height,
                                         const Trajectory& keyframes = {}, const Trajectory& trajectory = {});
// The same of a mesh already built (write_map_outputs' main mesh).
std::vector<PreviewImage> write_previews(const std::string& out_dir, const TexturedMesh& mesh, int width, int height,
                                         const Trajectory& keyframes = {}, const Trajectory& trajectory = {});

}  // namespace seamesh
