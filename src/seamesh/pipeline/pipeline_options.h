#pragma once
// Options of the whole-system run (`seamesh run`), settings keys Pipeline.* and Output.*.
#include <string>

#include "seamesh/core/option_table.h"
#include "seamesh/core/settings.h"
#include "seamesh/core/thread_priority.h"

namespace seamesh {

// What a run does with a bad frame: one whose files cannot be loaded or
// fail the checks (unreadable or corrupt image, colour and depth of different
// sizes, an image not of the camera's size).
enum class BadFramePolicy {
  kStop,  // stop there, write the outputs of the frames before it, then fail
  kSkip,  // warn naming the frame and file, count it, go on
};

// Keys, ranges and documentation of every field: pipeline_options.cc.
struct PipelineOptions {
  // Real-time mode: frames at their recorded rate through threaded stages,
  // dropped (counted) where a stage falls behind. Off: every frame, in order.
  bool realtime = false;
  // Sequential mode: loading and enhancement, tracking and meshing overlap on
  // three threads, each stage in frame order; the outputs are the same (to rounding).
  bool overlap = true;
  // Frames [first_frame, last_frame) of the dataset; last_frame -1 = to the end.
  int first_frame = 0;
  int last_frame = -1;
  double rate = 1.0;       // real-time playback speed, x the recorded rate
  int drop_every = 0;      // drop every K-th frame (a test hook); 0 = off
  int queue_capacity = 2;  // frames per queue between stages (real-time mode)
  int save_every_keyframes = 0;
  int feature_stats_every = 15;
  int preview_width = 800;
  int preview_height = 600;
  BadFramePolicy on_bad_frame = BadFramePolicy::kStop;
  BackgroundPriority background_priority = BackgroundPriority::kIdle;  // real-time mode's background threads
  int tracker_rt_priority = 1;  // real-time mode: SCHED_FIFO priority of enhancement and tracking; 0: normal

  // Throws SettingsError naming the key when a value is out of range.
  void check() const;
};

// The declaration of the Pipeline.* and Output.* keys.
const OptionTable<PipelineOptions>& pipeline_option_table();

PipelineOptions read_pipeline_options(const Settings& s);

// "stop" / "skip".
const char* to_string(BadFramePolicy p);

}  // namespace seamesh
