#include "seamesh/pipeline/pipeline_options.h"

#include <fmt/format.h>

#include "seamesh/core/error.h"

namespace seamesh {

const OptionTable<PipelineOptions>& pipeline_option_table() {
  using P = PipelineOptions;
  using R = OptionRange;
  static const OptionTable<P> table = [] {
    OptionTable<P> t("Pipeline and output", "Read by `run` and `demo`.");
    t.flag("Pipeline.realtime", &P::realtime,
           "Real-time mode, for live use: a player releases the frames at their recorded rate, and "
           "enhancement, tracking (with local mapping in its own thread) and meshing run as stages on their own "
           "threads. A stage that falls behind sheds work where none has been spent yet: a frame waiting for "
           "enhancement is dropped when a newer one arrives (`tracking_behind`), and meshing of a non-keyframe "
           "when the mesh queue is full (`mapping_behind`). Drops are counted in timings.csv and summary.json. "
           "Off: every frame in order, deterministically. Same as `--realtime`.");
    t.flag("Pipeline.overlap", &P::overlap,
           "Sequential mode: loading and enhancement, tracking (with local mapping inline) and meshing run on "
           "three threads, each stage taking the frames in order through queues that wait instead of dropping. "
           "The outputs are those of the one-thread run (to rounding), in less wall time. Off: one thread does "
           "everything, frame by frame (for profiling one stage, or on a one-core machine).");
    t.real("Pipeline.rate", &P::rate, R::left_open(0, 100), "x recorded rate",
           "Real-time mode plays the recording this many times faster than it was recorded. Above 1 it stands "
           "in for a slower computer. Same as `--rate`.");
    t.integer("Pipeline.drop_every", &P::drop_every, R::at_least(0), "frames",
              "Drops every K-th frame of the range before tracking, in either mode, counted as `forced`. A test "
              "hook: a sequential run with the same K tracks the frames a live run gets. Same as "
              "`--drop-every`.")
        .rule("0 (off) or at least 2");
    t.integer("Pipeline.first_frame", &P::first_frame, R::at_least(0), "frame index",
              "The first dataset frame to process (`--frames A:`).");
    t.integer("Pipeline.last_frame", &P::last_frame, R::at_least(-1), "frame index",
              "Processing stops before this frame (exclusive; `--frames :B`); -1 = to the end.")
        .rule("-1, or above first_frame");
    t.integer("Pipeline.queue_capacity", &P::queue_capacity, R::closed(1, 1000), "frames",
              "Real-time mode: the frames that may wait for enhancement, and the tracked frames that may wait "
              "for meshing (keyframes are never dropped, so they may exceed it). Larger absorbs longer stalls "
              "at the cost of latency.");
    t.enumeration("Pipeline.background_priority", &P::background_priority,
                  std::vector<std::pair<std::string, BackgroundPriority>>{{"idle", BackgroundPriority::kIdle},
                                                                          {"nice", BackgroundPriority::kNice}},
                  "Real-time mode: how the background threads (frame decoding, meshing, loop closing and its "
                  "global BA, the map-size accounting) give way to enhancement and tracking. "
                  "`idle`: Linux's SCHED_IDLE (nice 19 where the system refuses it), so they run on the cores the "
                  "tracker leaves, and a waking tracker takes the core from them (the kernel's fair share can "
                  "still make it wait a few ms, which Pipeline.tracker_rt_priority removes); `nice`: only nice "
                  "levels (meshing 10, accounting 15, the global BA 19), with which the tracker waits a "
                  "scheduler slice of a few ms behind them more often. Local mapping keeps the tracker's priority. Choose `nice` on a machine whose "
                  "cores are saturated, where idle threads would starve.");
    t.integer("Pipeline.tracker_rt_priority", &P::tracker_rt_priority, R::closed(0, 99), "SCHED_FIFO priority",
              "Real-time mode: the enhancement and tracking threads run under Linux's real-time policy "
              "SCHED_FIFO at this priority, so that no other thread of this or another process delays a pose "
              "by taking their core. It needs root, CAP_SYS_NICE or `ulimit -r` of at least this value; where "
              "refused, they run at normal priority (the log says so). 0: normal priority. Raise it above "
              "other real-time processes on a vehicle that must not delay the tracker.");
    t.enumeration("Pipeline.on_bad_frame", &P::on_bad_frame,
                  std::vector<std::pair<std::string, BadFramePolicy>>{{"stop", BadFramePolicy::kStop},
                                                                      {"skip", BadFramePolicy::kSkip}},
                  "A frame that cannot be loaded or checked (unreadable or corrupt image, wrong size): `stop` "
                  "writes the complete outputs of the frames before it, records the error in summary.json and "
                  "exits 1; `skip` warns naming the frame and file, goes on, and counts it (`skipped_frames`).");
    t.integer("Output.save_every_keyframes", &P::save_every_keyframes, R::at_least(0), "keyframes",
              "Also writes the map and trajectory every K keyframes, so that a crash leaves a usable map; 0 = "
              "only at the end. Same as `--save-every`.");
    t.integer("Output.feature_stats_every", &P::feature_stats_every, R::at_least(0), "frames",
              "Counts GFTT/ORB features on the raw and enhanced images every K frames for the report's chart; "
              "0 = off. Not part of the timings.");
    t.integer("Output.preview_width", &P::preview_width, R::closed(16, 8192), "px",
              "Width of the report's preview renders.");
    t.integer("Output.preview_height", &P::preview_height, R::closed(16, 8192), "px",
              "Height of the report's preview renders.");
    t.cross_check([](const P& o) {
      if (o.drop_every == 1)
        throw SettingsError("key 'Pipeline.drop_every' is 1 but must be 0 (off) or at least 2");
      if (o.last_frame >= 0 && o.last_frame <= o.first_frame)
        throw SettingsError(fmt::format("keys 'Pipeline.first_frame' and 'Pipeline.last_frame': the frame range "
                                        "[{}, {}) is empty",
                                        o.first_frame, o.last_frame));
    });
    return t;
  }();
  return table;
}

void PipelineOptions::check() const { pipeline_option_table().check(*this); }

const char* to_string(BadFramePolicy p) { return p == BadFramePolicy::kSkip ? "skip" : "stop"; }

PipelineOptions read_pipeline_options(const Settings& s) { return pipeline_option_table().read(s); }

}  // namespace seamesh
