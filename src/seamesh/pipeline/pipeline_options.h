#pragma once
// Options of the whole-system run (`seamesh run`), settings keys Pipeline.* and Output.*.
#include <string>

#include "seamesh/core/settings.h"

namespace seamesh {

// What a run does with a bad frame: one whose files cannot be loaded or
// fail the checks (unreadable or corrupt image, colour and depth of different
// sizes, an image not of the camera's size).
enum class BadFramePolicy {
  kStop,  // stop there, write the outputs of the frames before it, then fail
  kSkip,  // warn naming the frame and file, count it, go on
};

struct PipelineOptions {
  // Real-time mode: a player thread delivers frames at their recorded rate,
  // tracking and mapping run in their own threads joined by bounded queues,
  // and frames are dropped (counted) when a stage falls behind. Off: every
  // frame is processed in order, deterministically (the tests use this).
  bool realtime = false;
  // Frames [first_frame, last_frame) of the dataset; last_frame -1 = to the end.
  int first_frame = 0;
  int last_frame = -1;
  // Pipeline.rate: real-time mode plays the recording this many times faster
  // than it was recorded (1 = the recorded rate). Above 1 it stands in for a
  // computer slower than the one the run is on. Range (0, 100].
  double rate = 1.0;
  // Pipeline.drop_every: drop every K-th frame of the range (the K-th, 2K-th,
  // ...) before tracking, in either mode, counted as "forced" drops. A test
  // hook: a sequential run with the same K tracks exactly the frames a live
  // run gets when it drops those. 0 = off.
  int drop_every = 0;
  // Capacity of each queue between stages in real-time mode, frames.
  int queue_capacity = 2;
  // Write the map and trajectory every K keyframes as well as at the end, so
  // a crash leaves a valid map of what was built (0 = only at the end).
  int save_every_keyframes = 0;
  // Count GFTT and ORB features on the raw and the enhanced image every K
  // frames for the report's feature chart (0 = off). Not part of the timings.
  int feature_stats_every = 5;
  // Preview renders for the report, pixels.
  int preview_width = 800;
  int preview_height = 600;
  // Pipeline.on_bad_frame: stop or skip (see BadFramePolicy).
  BadFramePolicy on_bad_frame = BadFramePolicy::kStop;

  // Throws SettingsError naming the key when a value is out of range.
  void check() const;
};

PipelineOptions read_pipeline_options(const Settings& s);

// "stop" / "skip".
const char* to_string(BadFramePolicy p);

}  // namespace seamesh
