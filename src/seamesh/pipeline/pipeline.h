#pragma once
// The whole system: enhance -> track -> mesh, frame by frame, and the output
// folder a user opens (see README "Outputs").
#include <atomic>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/settings.h"
#include "seamesh/eval/ate.h"
#include "seamesh/io/dataset.h"
#include "seamesh/pipeline/pipeline_options.h"
#include "seamesh/report/report.h"
#include "seamesh/tracking/loop_closing.h"

namespace seamesh {

class MeshMapper;

// What stopped a run early: the frame it happened at and the message.
struct RunError {
  int frame = -1;
  std::string message;
};

// A loop closure or map merge of the run (tracking::LoopEvent), with the two
// keyframes' camera centres in the final world frame.
struct LoopClosureRecord {
  tracking::LoopEvent event;
  Eigen::Vector3d query_position = Eigen::Vector3d::Zero(), match_position = Eigen::Vector3d::Zero();
};

struct RunSummary {
  std::string out_dir;
  std::string enhance_method;
  size_t frames = 0;          // frames of the range
  size_t processed = 0;       // frames that went through tracking
  size_t tracked = 0;         // frames with a pose
  size_t lost = 0;            // frames without a pose after initialisation
  size_t dropped = 0;         // frames dropped before tracking: forced (Pipeline.drop_every) or tracking behind
  size_t forced_drops = 0;    // of which forced
  size_t map_dropped = 0;     // real-time mode: tracked frames not meshed (mesh stage behind)
  size_t skipped = 0;         // bad frames skipped (Pipeline.on_bad_frame skip)
  int keyframes = 0;
  size_t vertices = 0, triangles = 0;
  double median_enhance_ms = 0, median_track_ms = 0, median_map_ms = 0, median_total_ms = 0;
  double median_stereo_ms = 0;  // stereo depth (part of enhance); 0 on RGB-D runs
  double median_inliers = 0;
  // Frame arrival to pose, ms, over the tracked frames.
  double median_latency_ms = 0, p99_latency_ms = 0;  // map inliers of the tracked frames (how well features hold)
  double wall_s = 0;
  bool interrupted = false;
  std::optional<RunError> error;  // set in summary.json when the run failed part-way
  std::optional<AteResult> ate;  // when the dataset has ground truth
  // RPE (no alignment, evo_rpe's rules) at 1 frame (consecutive poses) and at
  // 1 s (every start pose, as the TUM benchmark), when the dataset has ground
  // truth and enough poses match at that delta.
  std::optional<RpeResult> rpe_1_frame, rpe_1_s;
  bool loop_closing = false;     // loop closing ran (Tracking.loop_closing and a vocabulary)
  std::vector<LoopClosureRecord> loop_closures;
};

// Runs the pipeline over `dataset` and writes every output into `out_dir`.
// `settings` holds every stage's section (read here; unknown keys warned);
// `camera` is the calibrated camera. When `stop` becomes true (SIGINT), the
// run stops after the current frame and still writes a complete, consistent
// output folder for the frames processed so far. `compare_ate` adds rows
// from other runs (e.g. without enhancement) to the report's ATE table.
// A bad frame (one that cannot be loaded or fails the checks) is skipped or
// stops the run, as options.on_bad_frame says. When the run stops on a bad
// frame, or any stage throws, the other stages are stopped and joined, the
// outputs of the frames processed before it are written (summary.json
// records the error) and the exception is thrown on: Error naming the frame
// for a bad frame. Throws Error on bad input.
RunSummary run_pipeline(const Dataset& dataset, const PinholeCamera& camera, const Settings& settings,
                        const PipelineOptions& options, const std::string& out_dir,
                        const std::atomic<bool>* stop = nullptr, const std::vector<AteRow>& compare_ate = {});

// A live run (the ROS node): frames pushed by a sensor instead of played from
// a dataset, and observers of each result. The pipeline is the same, in
// real-time mode, with the same bounded, drop-oldest queues.
struct LiveRun {
  // Blocks until the next frame (index counting from 0, stamp, BGR8 colour,
  // metres depth of the camera's size); nullopt ends the run. Called on the
  // player thread.
  std::function<std::optional<RgbdFrame>()> next_frame;
  // Called on the tracking thread right after each frame is tracked, with its
  // enhanced image and pose (nullopt when not tracked): publish here.
  std::function<void(const RgbdFrame& frame, const cv::Mat& enhanced, const std::optional<Pose>& T_world_cam,
                     bool new_keyframe)>
      on_tracked;
  // Called on the mesh thread after each frame is meshed; the mapper must not
  // be kept beyond the call.
  std::function<void(const MeshMapper& mapper)> on_mapped;
  // Set by run_pipeline_live for as long as the run lasts (empty before and
  // after): writes the whole output folder, as at the end of a run, for the
  // frames so far. Call it from any thread, holding save_mutex.
  std::mutex save_mutex;
  std::function<void()> save_now;
};

// Runs the pipeline in real-time mode on frames from `live` until
// next_frame() returns nullopt or `stop` becomes true, then writes every
// output into `out_dir` like run_pipeline. Throws as run_pipeline.
RunSummary run_pipeline_live(LiveRun& live, const PinholeCamera& camera, const Settings& settings,
                             const PipelineOptions& options, const std::string& out_dir,
                             const std::atomic<bool>* stop = nullptr);

// The report's ATE row of a run ("physical", ...), when it has an ATE.
std::optional<AteRow> ate_row(const RunSummary& s);

// A short human-readable summary (several lines) of a run.
std::string format_summary(const RunSummary& s);

}  // namespace seamesh
