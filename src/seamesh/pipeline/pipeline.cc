#include "seamesh/pipeline/pipeline.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <limits>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <thread>
#include <unordered_set>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/core/stats.h"
#include "seamesh/core/thread_priority.h"
#include "seamesh/core/timer.h"
#include "seamesh/eval/map_size.h"
#include "seamesh/io/trajectory_io.h"
#include "seamesh/mapping/map_outputs.h"
#include "seamesh/mapping/mesh_mapper.h"
#include "seamesh/pipeline/bounded_queue.h"
#include "seamesh/pipeline/progress.h"
#include "seamesh/pipeline/run_outputs.h"
#include "seamesh/pipeline/settings_reference.h"
#include "seamesh/pipeline/stereo_stage.h"
#include "seamesh/render/rasterizer.h"
#include "seamesh/core/rolling_shutter.h"
#include "seamesh/report/report.h"
#include "seamesh/tracking/tracker.h"
#include "seamesh/water/enhancer.h"
#include "seamesh/water/feature_metrics.h"
#include "seamesh/water/track_image.h"

namespace fs = std::filesystem;

namespace seamesh {
namespace {

// A parallel_for_ body that does nothing: it starts OpenCV's worker threads.
class NoParallelWork final : public cv::ParallelLoopBody {
 public:
  void operator()(const cv::Range&) const override {}
};

// RPE of the run at one delta, or nothing when too few poses are that far apart.
// all_pairs: every start pose (the TUM benchmark's evaluate_rpe), not evo's stride of delta.
std::optional<RpeResult> rpe_or_none(const Trajectory& est, const Trajectory& gt, double delta, const char* unit,
                                     bool all_pairs) {
  RpeOptions o;
  o.delta = delta;
  o.delta_unit = unit;
  o.all_pairs = all_pairs;
  try {
    return compute_rpe(est, gt, o);
  } catch (const Error& ex) {
    spdlog::info("RPE at {} {} left out of the report: {}", delta, unit, ex.what());
    return std::nullopt;
  }
}

// A frame as the sensor delivered it, with its arrival time.
struct Delivery {
  RgbdFrame frame;
  Stopwatch since_arrival;
};

// A frame after enhancement, ready for the tracker.
struct Enhanced {
  RgbdFrame frame;      // as loaded
  cv::Mat enhanced;     // the enhancer's output (texture, feature stats)
  cv::Mat track_color;  // the tracker's image (TrackImageMaker)
  Stopwatch since_arrival;
  double enhance_ms = 0, track_gain = 1, track_lo = 0;
  double stereo_ms = -1;  // stereo depth of the frame (part of enhance_ms); -1: none
  int queue_depth = 0;  // frames waiting for enhancement behind this one
};

// Work off every stage's path, in order on one thread: the map-size
// accounting of each keyframe, the report's feature counts.
using BackgroundJob = std::function<void()>;

// The tracker's options, with the real-time threads' priority.
TrackingOptions pipeline_tracking_options(const Settings& s, const PipelineOptions& o) {
  TrackingOptions t = read_tracking_options(s);
  t.background = o.background_priority;
  return t;
}

// A frame that cannot be loaded or fails the checks, under the stop policy.
class BadFrameError : public IoError {
 public:
  using IoError::IoError;
};

std::string message_of(const std::exception_ptr& e) {
  try {
    std::rethrow_exception(e);
  } catch (const std::exception& ex) {
    return ex.what();
  } catch (...) {
    return "unknown exception";
  }
}

// What the tracking stage hands to the mapping stage.
struct MapJob {
  size_t record = 0;
  bool new_keyframe = false;
  bool loop_closed = false;  // a loop closure moved keyframes since the last job
  // The keyframe poses the mesh follows from this frame on, taken by the
  // tracking stage right after the frame (sequential modes); empty: the mesh
  // stage reads them itself when it needs them (real-time mode).
  std::optional<std::map<int, Pose>> kf_poses;
  MapperInput input;
};

// The mapper's options for `run`: Mapping.refine_poses is for external
// poses (`seamesh map`); here the poses are the tracker's, already refined
// against its own map, and trajectory.tum must stay the poses the mesh was
// made with, so it is turned off.
MappingOptions pipeline_mapping_options(const Settings& settings) {
  MappingOptions o = read_mapping_options(settings);
  if (o.refine_poses) {
    spdlog::warn("settings '{}': Mapping.refine_poses is for `seamesh map` with external poses; `run` maps with the "
                 "tracker's poses and ignores it",
                 settings.source());
    o.refine_poses = false;
  }
  return o;
}

class Runner {
 public:
  Runner(const Dataset& ds, const PinholeCamera& cam, const Settings& settings, const PipelineOptions& o,
         const std::string& out_dir, const std::atomic<bool>* stop, std::vector<AteRow> compare_ate,
         LiveRun* live = nullptr)
      : compare_ate_(std::move(compare_ate)), live_(live), ds_(ds), cam_(cam), settings_(settings), o_(o), out_(out_dir), stop_(stop),
        enhance_opts_(read_enhance_options(settings)),
        enhancer_(make_enhancer(enhance_opts_)),
        track_image_(read_track_image_options(settings), enhance_opts_.method),
        tracker_(cam, pipeline_tracking_options(settings, o), o.realtime),
        mapper_(cam, pipeline_mapping_options(settings)) {
    stereo_ = make_stereo_stage(ds, cam, settings);
    report_unused_keys(settings, "run");
    ensure_directory(out_);
    // Final atlas pages go to disk during the run (texture_scheduler.h); the
    // outputs copy them, and the folder goes when the run is done.
    atlas_dir_ = (fs::path(out_) / ".seamesh-atlas").string();
    std::error_code ec;
    fs::remove_all(atlas_dir_, ec);
    ensure_directory(atlas_dir_);
    mapper_.set_atlas_spill_dir(atlas_dir_);
    settings.write_effective((fs::path(out_) / "settings.yaml").string());
    spdlog::info("effective settings written to {}", (fs::path(out_) / "settings.yaml").string());
  }

  ~Runner() {
    std::error_code ec;
    fs::remove_all(atlas_dir_, ec);
  }
  Runner(const Runner&) = delete;
  Runner& operator=(const Runner&) = delete;

  RunSummary run() {
    // A live run has no end known in advance: it ends when its input does.
    const size_t first = live_ ? 0 : (size_t)o_.first_frame;
    const size_t last = live_                ? std::numeric_limits<size_t>::max()
                        : o_.last_frame < 0 ? ds_.size()
                                            : std::min(ds_.size(), (size_t)o_.last_frame);
    if (first >= last) throw Error(fmt::format("frame range [{}, {}) holds no frame of '{}' ({} frames)", first, last, ds_.root(), ds_.size()));
    summary_.frames = last - first;
    summary_.enhance_method = enhancer_->name();
    progress_ = std::make_unique<Progress>("frame", live_ ? 0 : last - first);
    Stopwatch wall;
    // Both loops catch what any stage throws (record_failure), stop and join
    // the other stages, and return: the outputs are written below either way.
    if (live_) {
      std::lock_guard<std::mutex> lock(live_->save_mutex);
      live_->save_now = [this] {
        std::lock_guard<std::mutex> mapper_lock(mapper_mutex_);
        summary_.frames = delivered_;
        write_outputs(true);
      };
    }
    if (o_.realtime) run_realtime(first, last);
    else run_sequential(first, last);
    if (live_) {
      std::lock_guard<std::mutex> lock(live_->save_mutex);
      live_->save_now = nullptr;
      summary_.frames = delivered_;
    }
    summary_.skipped = skipped_;
    progress_->finish();
    if (failure_) {
      summary_.wall_s = wall.elapsed_ms() / 1000.0;
      finish_failed();
    }
    tracker_.shutdown();
    summary_.wall_s = wall.elapsed_ms() / 1000.0;
    if (summary_.processed == 0 && summary_.skipped > 0)
      throw Error(fmt::format("all {} frames of '{}' were skipped as bad (Pipeline.on_bad_frame skip); the first: {}",
                              summary_.frames, ds_.root(), first_skip_message_));
    write_outputs(true);
    return summary_;
  }

 private:
  // Failure part-way: the outputs of the frames processed so far, with the
  // error in summary.json, then the exception thrown on.
  [[noreturn]] void finish_failed() {
    summary_.error = RunError{failure_->frame, failure_->message};
    if (summary_.processed > 0) {
      try {
        tracker_.shutdown();
        write_outputs(true);
        spdlog::warn("run stopped at frame {}: the outputs of the {} frames processed before it are in {}",
                     failure_->frame, summary_.processed, out_);
      } catch (const std::exception& e) {
        spdlog::error("run stopped at frame {}, and its partial outputs could not be written: {}", failure_->frame,
                      e.what());
      }
    }
    std::rethrow_exception(failure_->exception);
  }

  bool interrupt_requested() const { return stop_ && stop_->load(); }
  // A stage failed, or the user asked to stop: every stage winds down.
  bool stopping() const { return aborting_.load() || interrupt_requested(); }

  // Records the first failure of any stage (later ones are logged). `abort`:
  // the other stages stop now; otherwise (the player's input ended at a bad
  // frame) they finish the frames already delivered.
  void record_failure(int frame, std::exception_ptr e, bool abort) {
    {
      std::lock_guard<std::mutex> lock(failure_mutex_);
      if (!failure_) failure_ = Failure{frame, message_of(e), e};
      else spdlog::error("frame {}: {}", frame, message_of(e));
    }
    if (abort) aborting_ = true;
  }

  // Loads and checks frame i. A bad frame is thrown as BadFrameError naming
  // the frame (stop policy), or warned about, counted and skipped (nullopt).
  std::optional<RgbdFrame> load_frame(size_t i) {
    try {
      RgbdFrame f = ds_.load(i);
      if (f.color.cols != cam_.width() || f.color.rows != cam_.height())
        throw IoError(fmt::format("colour image '{}' is {}x{} but the camera in the settings is {}x{}", f.color_path,
                                  f.color.cols, f.color.rows, cam_.width(), cam_.height()));
      return f;
    } catch (const Error& e) {
      // Some of the dataset's messages name the frame already.
      const std::string what = e.what();
      const std::string msg = what.rfind("frame ", 0) == 0 ? what : fmt::format("frame {}: {}", i, what);
      if (o_.on_bad_frame == BadFramePolicy::kStop) throw BadFrameError(msg);
      spdlog::warn("{} (skipped: Pipeline.on_bad_frame skip)", msg);
      if (skipped_++ == 0) first_skip_message_ = msg;
      return std::nullopt;
    }
  }

  // Counts a frame dropped before tracking (a record with no times).
  void record_drop(int frame, double stamp_s, const char* reason) {
    FrameRecord rec;
    rec.frame = frame;
    rec.stamp_s = stamp_s;
    rec.drop = reason;
    std::lock_guard<std::mutex> lock(records_mutex_);
    records_.push_back(rec);
  }

  // Pipeline.drop_every: the forced drops of the test hook.
  bool forced_drop(size_t i, size_t first) const {
    return o_.drop_every > 0 && (i - first) % (size_t)o_.drop_every == (size_t)o_.drop_every - 1;
  }

  // Enhance and track one frame; returns the mapping job when it has a pose.
  // The enhancement stage: the enhanced image and the tracker's image.
  Enhanced enhance_frame(Delivery d, int queue_depth) {
    Enhanced e;
    e.frame = std::move(d.frame);
    e.since_arrival = d.since_arrival;
    e.queue_depth = queue_depth;
    Stopwatch sw;
    if (stereo_) {
      // Depth from the pair comes first: the physical enhancement needs it.
      StereoDepthResult sd = stereo_->compute(e.frame.color, e.frame.right);
      e.frame.color = sd.left_rect;
      e.frame.depth_m = sd.depth_m;
      e.stereo_ms = sw.elapsed_ms();
    }
    e.enhanced = enhancer_->enhance(e.frame.color, e.frame.depth_m);
    e.track_color = track_image_.make(e.frame.color, e.enhanced, enhancer_->track_gray());
    e.enhance_ms = sw.elapsed_ms();
    e.track_gain = track_image_.gain();
    e.track_lo = track_image_.lo();
    return e;
  }

  // Feature counts for the report (Output.feature_stats_every): inline in
  // the one-thread run, else a background job, off the tracker's path.
  void count_features(const Enhanced& e) {
    const RgbdFrame& f = e.frame;
    if (o_.feature_stats_every <= 0 || (f.index % o_.feature_stats_every) != 0) return;
    const double gr = gftt_count(f.color), ge = gftt_count(e.enhanced), orr = orb_count(f.color),
                 oe = orb_count(e.enhanced);
    // A checkpoint (the mesh stage's thread) may be reading them.
    std::lock_guard<std::mutex> lock(records_mutex_);
    features_.frame.push_back(f.index);
    features_.gftt_raw.push_back(gr);
    features_.gftt_enhanced.push_back(ge);
    features_.orb_raw.push_back(orr);
    features_.orb_enhanced.push_back(oe);
  }

  // Tracks one enhanced frame; returns the mapping job when it has a pose.
  std::optional<MapJob> track_frame(const Enhanced& e) {
    const RgbdFrame& f = e.frame;
    const cv::Mat& enhanced = e.enhanced;
    FrameRecord rec;
    rec.frame = f.index;
    rec.stamp_s = f.stamp_s;
    rec.queue_depth = e.queue_depth;
    rec.enhance_ms = e.enhance_ms;
    if (e.stereo_ms >= 0) {
      std::lock_guard<std::mutex> lock(records_mutex_);  // a checkpoint may be reading them
      stereo_ms_.push_back(e.stereo_ms);
    }
    rec.track_gain = e.track_gain;
    rec.track_lo = e.track_lo;
    RgbdFrame tf = f;
    tf.color = e.track_color;
    const TrackResult tr = tracker_.track(tf);
    if (live_ && live_->on_tracked) live_->on_tracked(f, enhanced, tr.T_world_cam, tr.new_keyframe);
    rec.latency_ms = e.since_arrival.elapsed_ms();
    record_track_result(tr, &rec);
    last_state_ = tr.state;
    if (const size_t n = tracker_.num_loop_events(); n > seen_loop_events_) {
      rec.event = tracker_.loop_events().back().kind;
      seen_loop_events_ = n;
      loop_pending_ = true;
    }
    if (tr.new_keyframe) {
      ++keyframes_since_save_;
      // Keyframes feed the point-cloud / voxel comparison of the report (not
      // timed): inline in the one-thread run, else a background job (it
      // costs tens of ms per keyframe as the set grows).
      if (tr.T_world_cam) {
        BackgroundJob add = [this, depth_m = f.depth_m, T = *tr.T_world_cam] {
          map_size_.add_keyframe(cam_, depth_m, T);
        };
        if (background_jobs_) background_jobs_->push(std::move(add));
        else add();
      }
    }
    size_t index;
    {
      std::lock_guard<std::mutex> lock(records_mutex_);
      index = records_.size();
      records_.push_back(rec);
      if (rec.tracked) {
        ++summary_.tracked;
      } else if (tr.state != TrackingState::kNotInitialized) {
        ++summary_.lost;
      }
      ++summary_.processed;
    }
    if (!tr.T_world_cam || tr.reference_keyframe_id < 0) {
      last_tracked_.reset();
      return std::nullopt;
    }
    MapJob job;
    job.record = index;
    job.new_keyframe = tr.new_keyframe;
    job.loop_closed = loop_pending_;
    loop_pending_ = false;
    MapperInput& in = job.input;
    in.frame_index = f.index;
    in.stamp_s = f.stamp_s;
    in.color = enhanced;
    in.color_raw = f.color;  // used when Mapping.texture_source is raw or both
    in.depth_m = f.depth_m;
    in.T_world_cam = *tr.T_world_cam;
    in.anchor_id = tr.reference_keyframe_id;
    // The camera's velocity over this frame, for the mapper's rolling-shutter
    // model (Mapping.rolling_shutter, Camera.rolling_shutter_line_s); zero after a gap.
    if (last_tracked_)
      camera_velocity(last_tracked_->T_world_cam, last_tracked_->stamp_s, in.T_world_cam, f.stamp_s,
                      &in.omega_cam_rad_s, &in.v_cam_m_s);
    last_tracked_ = StampedPose{f.stamp_s, in.T_world_cam};
    return job;
  }

  // Mesh one tracked frame. Only the mapping stage touches the mapper.
  void map_frame(MapJob& job) {
    if (!job.kf_poses && needs_keyframe_poses(job, kf_poses_)) job.kf_poses = tracker_.keyframe_poses();
    if (job.kf_poses) {
      // Local BA and loop closures move keyframes: the mesh follows its anchors.
      std::map<int, Pose> poses = std::move(*job.kf_poses);
      mapper_.update_poses(poses);
      if (job.loop_closed) {
        // Surfaces laid twice across the loop now coincide: keep one copy.
        std::vector<int> moved;
        for (const auto& [id, T] : poses) {
          auto it = kf_poses_.find(id);
          if (it == kf_poses_.end() || !it->second.isApprox(T, 1e-9)) moved.push_back(id);
        }
        const SurfaceMergeStats ms = mapper_.merge_duplicate_surfaces(moved);
        spdlog::debug("loop closure: {} anchors moved, {} duplicated faces, {} removed, {} re-textured ({:.1f} ms)",
                      moved.size(), ms.faces_duplicated, ms.faces_removed, ms.faces_retextured, ms.ms);
      }
      kf_poses_ = std::move(poses);
    }
    auto it = kf_poses_.find(job.input.anchor_id);
    if (it == kf_poses_.end()) return;  // anchor already culled: nothing to anchor to
    job.input.T_world_anchor = it->second;
    const MappingFrameStats st = mapper_.integrate(job.input);
    mesh_vertices_ = mapper_.num_vertices();
    if (live_ && live_->on_mapped) live_->on_mapped(mapper_);
    std::lock_guard<std::mutex> lock(records_mutex_);
    records_[job.record].map_ms = st.time_ms;
    records_[job.record].mapped = true;
    map_stats_.push_back(st);
  }

  // A new keyframe, a closure or an anchor the mesh has no pose for: the
  // mesh stage must take the keyframe poses again before this frame.
  static bool needs_keyframe_poses(const MapJob& job, const std::map<int, Pose>& known) {
    return job.new_keyframe || job.loop_closed || !known.count(job.input.anchor_id);
  }

  // Overlapped sequential mode: the tracking stage takes the keyframe poses
  // the mesh stage needs right after the frame, as the one-thread run reads
  // them, so that the mesh does not depend on how far tracking has run ahead.
  void attach_keyframe_poses(MapJob& job) {
    if (!needs_keyframe_poses(job, snapshot_poses_)) return;
    snapshot_poses_ = tracker_.keyframe_poses();
    job.kf_poses = snapshot_poses_;
  }

  // Called by the tracking thread; the mapper belongs to the mapping stage,
  // so its size is read from what that stage published.
  void progress(size_t done) {
    const TrackingState state = last_state_.load();
    progress_->update(done, fmt::format("{}  keyframes {}  mesh {} vertices", to_string(state),
                                        tracker_.num_keyframes(), mesh_vertices_.load()));
  }

  // Writes the map so far every K keyframes. Called by whichever thread owns
  // the mapper: the main loop in sequential mode, the mapping thread in
  // real-time mode (the tracker's getters lock its map, records_ its mutex).
  void maybe_checkpoint() {
    if (o_.save_every_keyframes <= 0 || keyframes_since_save_.load() < o_.save_every_keyframes) return;
    keyframes_since_save_ = 0;
    write_outputs(false);
    spdlog::info("checkpoint: map written to {} ({} keyframes, {} vertices)", out_, tracker_.num_keyframes(),
                 mapper_.num_vertices());
  }

  // Hands an enhanced frame to the tracking stage, waiting for room, then
  // counts its features when the report samples this frame (after the push:
  // off the tracker's path). False: the queue was closed.
  bool pass_to_tracking(BoundedQueue<Enhanced>& enhanced, Enhanced e) {
    const bool stats = o_.feature_stats_every > 0 && e.frame.index % o_.feature_stats_every == 0;
    Enhanced copy;
    if (stats) copy = e;  // images are shared, not copied
    if (!enhanced.push_wait(std::move(e))) return false;
    // On the background thread: beside the tracker, it would take its core.
    if (stats) background_jobs_->push([this, copy] { count_features(copy); });
    return true;
  }

  // The background jobs' thread: every job of `jobs`, in order, until the
  // queue is closed; `lowered`: at the real-time mode's background priority.
  std::thread start_background_jobs(BoundedQueue<BackgroundJob>& jobs, bool lowered) {
    return std::thread([this, &jobs, lowered] {
      name_this_thread("sm-background");
      if (lowered) make_this_thread_background(o_.background_priority, 15);
      long seen = -1;
      try {
        while (auto job = jobs.pop()) {
          // Started between two of the tracker's frames: beside one, it would slow it down even on another core.
          if (lowered) tracker_.frame_gate().pass(seen, tracking::FrameGate::kMaxWaitMs);
          (*job)();
        }
      } catch (...) {
        record_failure(-1, std::current_exception(), true);
      }
    });
  }

  // The mesh stage of both threaded modes: every job in order. A failure is
  // recorded and closes the queue, so the tracking stage never waits on a
  // queue nobody reads. `lowered`: at the real-time mode's background
  // priority, since a pose is what a vehicle waits for, and a mesh update can
  // come a frame later.
  std::thread start_mesh_stage(BoundedQueue<MapJob>& jobs, bool lowered) {
    return std::thread([this, &jobs, lowered] {
      name_this_thread("sm-mesh");
      if (lowered && !make_this_thread_background(o_.background_priority, 10))
        spdlog::debug("could not lower the mesh thread's priority");
      int frame = -1;
      try {
        while (auto job = jobs.pop()) {
          frame = job->input.frame_index;
          // A live run's save_now writes the outputs from another thread.
          std::lock_guard<std::mutex> lock(mapper_mutex_);
          map_frame(*job);
          maybe_checkpoint();
        }
      } catch (...) {
        record_failure(frame, std::current_exception(), true);
        jobs.close();
      }
    });
  }

  // The end of a threaded mode; nothing here throws, so every thread is
  // joined before run() goes on.
  template <class... Queues>
  void end_stages(std::initializer_list<std::thread*> threads, Queues&... queues) {
    (queues.close(), ...);
    for (std::thread* t : threads) t->join();
    background_jobs_ = nullptr;
  }

  void run_sequential(size_t first, size_t last) {
    if (o_.overlap && !live_) run_overlapped(first, last);
    else run_serial(first, last);
  }

  // Every stage of every frame on this thread, in order.
  void run_serial(size_t first, size_t last) {
    for (size_t i = first; i < last; ++i) {
      if (interrupt_requested()) {
        summary_.interrupted = true;
        break;
      }
      try {
        if (forced_drop(i, first)) {
          record_drop((int)i, ds_.stamp_s(i), kDropForced);
          continue;
        }
        std::optional<RgbdFrame> f = load_frame(i);
        if (!f) continue;
        const Enhanced e = enhance_frame(Delivery{std::move(*f), Stopwatch()}, 0);
        count_features(e);
        auto job = track_frame(e);
        if (job) map_frame(*job);
        progress(i - first + 1);
        maybe_checkpoint();
      } catch (...) {
        record_failure((int)i, std::current_exception(), true);
        break;
      }
    }
  }

  // Sequential mode with Pipeline.overlap: loading and enhancement, tracking
  // (local mapping and loop closing inline) and meshing on three threads,
  // plus the background jobs on a fourth. Each stage takes the frames in
  // order through queues that wait instead of dropping, and the mesh stage
  // gets the keyframe poses the tracker had right after each frame, so every
  // stage sees what it sees in run_serial and the outputs are the same (to
  // rounding: heap addresses, and the alignment Eigen's sums start from,
  // differ between runs on one thread too).
  void run_overlapped(size_t first, size_t last) {
    BoundedQueue<Enhanced> enhanced((size_t)o_.queue_capacity);
    BoundedQueue<MapJob> jobs((size_t)o_.queue_capacity);
    BoundedQueue<BackgroundJob> background(1, [](const BackgroundJob&) { return false; });
    background_jobs_ = &background;
    snapshot_poses_.clear();
    // A failure here ends the input, as a bad frame ends the one-thread run:
    // the frames before it are still tracked and meshed.
    std::thread loader([&] {
      name_this_thread("sm-loader");
      size_t i = first;
      try {
        for (; i < last && !stopping(); ++i) {
          if (forced_drop(i, first)) {
            record_drop((int)i, ds_.stamp_s(i), kDropForced);
            continue;
          }
          std::optional<RgbdFrame> f = load_frame(i);
          if (!f) continue;
          if (!pass_to_tracking(enhanced, enhance_frame(Delivery{std::move(*f), Stopwatch()}, 0))) break;
        }
      } catch (...) {
        record_failure((int)i, std::current_exception(), false);
      }
      enhanced.close();
    });
    std::thread background_thread = start_background_jobs(background, false);
    // The mesh stage drains its queue after a tracking failure, as the
    // one-thread run has meshed every frame before the failing one.
    std::thread mapping = start_mesh_stage(jobs, false);
    int frame = -1;
    try {
      while (auto e = enhanced.pop()) {
        if (aborting_) break;
        if (interrupt_requested()) {
          summary_.interrupted = true;
          break;
        }
        frame = e->frame.index;
        auto job = track_frame(*e);
        if (job) {
          attach_keyframe_poses(*job);
          if (!jobs.push_wait(std::move(*job))) break;
        }
        progress(e->frame.index - first + 1);
      }
    } catch (...) {
      record_failure(frame, std::current_exception(), true);
    }
    end_stages({&loader, &mapping, &background_thread}, enhanced, jobs, background);
  }

  // Real-time mode: player -> enhancement -> tracking -> meshing, each on its
  // own thread (local mapping has the tracker's). Frames are dropped only
  // where no work has been spent on them: before enhancement when a newer
  // frame arrives (tracking_behind), and meshing of non-keyframes when the
  // mesh stage is behind (mapping_behind). An enhanced frame always reaches
  // the tracker.
  void run_realtime(size_t first, size_t last) {
    // OpenCV starts its worker threads on first use, with the policy of the
    // thread that uses it: started here, they are neither background nor
    // real-time threads, whichever stage calls first. The body is static, not
    // a lambda on this stack: the workers' last reads of it are ordered by
    // OpenCV's pool, which ThreadSanitizer cannot see, before this frame's
    // next use of the same stack slot.
    static const NoParallelWork no_work;
    cv::parallel_for_(cv::Range(0, std::max(1, cv::getNumThreads())), no_work);
    BoundedQueue<RgbdFrame> decoded(2);
    BoundedQueue<Delivery> frames(o_.queue_capacity);
    BoundedQueue<Enhanced> enhanced(1);
    // A keyframe's mapping job is never dropped: the mesh is anchored to it.
    BoundedQueue<MapJob> jobs(o_.queue_capacity, [](const MapJob& j) { return !j.new_keyframe; });
    // Every job is kept, at background priority.
    BoundedQueue<BackgroundJob> background(1, [](const BackgroundJob&) { return false; });
    background_jobs_ = &background;
    // The reader decodes the frames ahead of their release, at background
    // priority: a camera delivers decoded images, and decoding them is not
    // the tracker's work. A bad frame under the stop policy ends the input
    // there: the frames already delivered are still tracked and meshed.
    std::thread reader([&] {
      name_this_thread("sm-reader");
      make_this_thread_background(o_.background_priority, 0);
      size_t i = first;
      long seen = -1;
      try {
        for (; !live_ && i < last && !stopping() && !input_ended_; ++i) {
          if (forced_drop(i, first)) {
            record_drop((int)i, ds_.stamp_s(i), kDropForced);
            continue;
          }
          tracker_.frame_gate().pass(seen, tracking::FrameGate::kMaxWaitMs);  // as the background jobs
          std::optional<RgbdFrame> f = load_frame(i);
          if (f && !decoded.push_wait(std::move(*f))) break;
        }
      } catch (...) {
        record_failure((int)i, std::current_exception(), false);
      }
      decoded.close();
    });
    // The player stands in for the sensor: it releases the frames at their
    // recorded rate (times Pipeline.rate).
    std::thread player([&] {
      name_this_thread("sm-player");
      if (live_) {
        feed_live(frames);
        return;
      }
      const auto t0 = std::chrono::steady_clock::now();
      const double s0 = ds_.stamp_s(first);
      while (auto f = decoded.pop()) {
        if (stopping() || input_ended_) break;
        std::this_thread::sleep_until(t0 + std::chrono::duration<double>((ds_.stamp_s(f->index) - s0) / o_.rate));
        if (auto old = frames.push(Delivery{std::move(*f), Stopwatch()}))
          record_drop(old->frame.index, old->frame.stamp_s, kDropTrackingBehind);
      }
      decoded.close();  // a reader waiting to push gives up
      frames.close();
    });
    std::thread enhancement([&] {
      name_this_thread("sm-enhance");
      const ScopedRealtimePriority rt(o_.tracker_rt_priority);
      int frame = -1;
      try {
        while (auto d = frames.pop()) {
          if (aborting_) break;
          frame = d->frame.index;
          if (!pass_to_tracking(enhanced, enhance_frame(std::move(*d), (int)frames.size()))) break;
        }
      } catch (...) {
        // As a bad frame ends the player's input: the frames already
        // enhanced are still tracked and meshed, the player stops.
        record_failure(frame, std::current_exception(), false);
        input_ended_ = true;
      }
      enhanced.close();
    });
    std::thread background_thread = start_background_jobs(background, true);
    std::thread mapping = start_mesh_stage(jobs, true);
    // Last: threads started from here on would inherit it.
    const ScopedRealtimePriority rt(o_.tracker_rt_priority);
    if (o_.tracker_rt_priority > 0 && !rt.active())
      spdlog::info("real-time mode: SCHED_FIFO refused (it needs root, CAP_SYS_NICE or ulimit -r of at least {}); "
                   "enhancement and tracking run at normal priority",
                   o_.tracker_rt_priority);
    size_t done = 0;
    int frame = -1;
    try {
      while (auto e = enhanced.pop()) {
        if (aborting_) break;
        if (interrupt_requested()) {
          summary_.interrupted = true;
          continue;  // drain
        }
        frame = e->frame.index;
        auto job = track_frame(*e);
        if (job) {
          if (auto old = jobs.push(std::move(*job))) {
            std::lock_guard<std::mutex> lock(records_mutex_);
            records_[old->record].drop = kDropMappingBehind;
          }
        }
        ++done;
        progress(done);
      }
    } catch (...) {
      record_failure(frame, std::current_exception(), true);
    }
    // The drain and the final flush at normal priority: on cores that other
    // work keeps busy, the background threads would hardly run at all.
    const int raised = raise_background_threads();
    spdlog::debug("real-time mode: {} background threads back at normal priority for the end of the run", raised);
    end_stages({&reader, &player, &enhancement, &mapping, &background_thread}, decoded, frames, enhanced, jobs,
               background);
  }

  // The live run's player: frames as the sensor pushes them, the oldest
  // dropped when tracking is behind, as the dataset player does.
  void feed_live(BoundedQueue<Delivery>& frames) {
    try {
      while (!stopping() && !input_ended_) {
        std::optional<RgbdFrame> f = live_->next_frame();
        if (!f) break;
        ++delivered_;
        if (auto old = frames.push(Delivery{std::move(*f), Stopwatch()}))
          record_drop(old->frame.index, old->frame.stamp_s, kDropTrackingBehind);
      }
    } catch (...) {
      record_failure(-1, std::current_exception(), false);
    }
    frames.close();
  }

  // Every output of the run so far, written in full into a hidden folder
  // beside the others, then moved into the output folder in one burst
  // (commit_staged_files): a checkpoint, a second Ctrl-C or a crash leaves
  // the previous complete set or the new one, never a mix.
  void write_outputs(bool final_write) {
    write_dir_ = (fs::path(out_) / ".seamesh-staging").string();
    std::error_code ec;
    fs::remove_all(write_dir_, ec);
    ensure_directory(write_dir_);
    write_staged_outputs(final_write);
    commit_staged_files(write_dir_, out_);
  }

  void write_staged_outputs(bool final_write) {
    // A snapshot of the frame records: in real-time mode the tracking thread
    // goes on while a checkpoint is written.
    std::vector<FrameRecord> records;
    std::vector<double> stereo_ms;
    {
      std::lock_guard<std::mutex> lock(records_mutex_);
      records = records_;
      stereo_ms = stereo_ms_;
    }
    std::stable_sort(records.begin(), records.end(),
                     [](const FrameRecord& a, const FrameRecord& b) { return a.frame < b.frame; });
    // Refined poses: every tracked frame relative to its keyframe after
    // local BA (the tracker keeps one record per frame it returned a pose for).
    Trajectory est = tracker_.trajectory();
    // A checkpoint runs beside the tracking stage, which may have tracked a
    // frame after the snapshot above: keep the poses of the snapshot's frames
    // so that trajectory.tum and tracking.csv are one set.
    if (!final_write) {
      std::unordered_set<double> tracked;
      for (const auto& r : records)
        if (r.tracked) tracked.insert(r.stamp_s);
      est.erase(std::remove_if(est.begin(), est.end(), [&](const StampedPose& p) { return !tracked.count(p.stamp_s); }),
                est.end());
    }
    // A checkpoint of the overlapped sequential mode keeps the poses the mesh
    // stage has: taking newer ones would change the mesh that follows.
    if (final_write || o_.realtime || !o_.overlap) kf_poses_ = tracker_.keyframe_poses();
    mapper_.update_poses(kf_poses_);
    write_tum((fs::path(write_dir_) / "trajectory.tum").string(), est);
    write_tum((fs::path(write_dir_) / "keyframes.tum").string(), tracker_.keyframe_trajectory());
    {
      Trajectory online;
      for (const auto& r : records)
        if (r.tracked) online.push_back({r.stamp_s, r.T_world_cam_online});
      write_tum((fs::path(write_dir_) / "trajectory_online.tum").string(), online);
    }
    summary_.loop_closing = tracker_.loop_closing_active();
    summary_.loop_closures.clear();
    // The tracker counts the frames it was given; outputs name dataset frames.
    std::map<int, int> frame_of_keyframe;
    for (const auto& r : records)
      if (r.keyframe_id >= 0) frame_of_keyframe[r.keyframe_id] = r.frame;
    for (const auto& e : tracker_.loop_events()) {
      LoopClosureRecord c;
      c.event = e;
      if (auto it = frame_of_keyframe.find(e.keyframe_id); it != frame_of_keyframe.end()) c.event.frame_id = it->second;
      if (auto it = frame_of_keyframe.find(e.matched_keyframe_id); it != frame_of_keyframe.end())
        c.event.matched_frame_id = it->second;
      // (+ 0.0: no "-0" in the file)
      if (auto it = kf_poses_.find(e.keyframe_id); it != kf_poses_.end())
        c.query_position = it->second.translation().array() + 0.0;
      if (auto it = kf_poses_.find(e.matched_keyframe_id); it != kf_poses_.end())
        c.match_position = it->second.translation().array() + 0.0;
      summary_.loop_closures.push_back(c);
    }
    write_timings_csv((fs::path(write_dir_) / "timings.csv").string(), records);
    write_tracking_csv((fs::path(write_dir_) / "tracking.csv").string(), records, track_image_.mode());
    TexturedMesh mesh;  // the main mesh as written, for the previews
    const MapOutputPaths paths = write_map_outputs(write_dir_, mapper_, est, map_stats_, final_write ? &mesh : nullptr);
    summary_.keyframes = tracker_.num_keyframes();
    summary_.vertices = paths.vertices;
    summary_.triangles = paths.triangles;
    summarise_records(records, &summary_);
    summary_.median_stereo_ms = stereo_ms.empty() ? 0.0 : median(stereo_ms);
    if (!final_write) return;

    Trajectory gt_aligned;
    const auto gt = ds_.ground_truth();
    if (gt && est.size() >= 3) {
      try {
        AteOptions ao;
        ao.align = Alignment::kSe3;
        ao.max_dt_s = 0.01;
        // Only the ground truth of the frames this run processed (--frames A:B).
        std::vector<double> run_stamps;
        for (const auto& r : records)
          if (r.processed) run_stamps.push_back(r.stamp_s);
        const Trajectory gt_run = crop_to_span(*gt, run_stamps, ao.max_dt_s);
        summary_.ate = compute_ate(est, gt_run, ao);
        summary_.rpe_1_frame = rpe_or_none(est, gt_run, 1.0, "frames", false);
        summary_.rpe_1_s = rpe_or_none(est, gt_run, 1.0, "s", true);
        gt_aligned = ground_truth_in_estimate_world(est, gt_run, *summary_.ate);
        write_tum((fs::path(write_dir_) / "groundtruth_aligned.tum").string(), gt_aligned);
      } catch (const Error& ex) {
        spdlog::warn("ATE not computed: {}", ex.what());
      }
    }
    const std::vector<PreviewImage> previews = write_previews(write_dir_, mesh, o_.preview_width, o_.preview_height,
                                                              tracker_.keyframe_trajectory(), est);
    RunContext ctx;
    ctx.dataset = &ds_;
    ctx.camera = cam_;
    ctx.options = o_;
    ctx.mesh = paths;
    ctx.map_size = &map_size_;
    ctx.settings_source = settings_.source();
    ctx.previews = previews;
    write_summary_json((fs::path(write_dir_) / "summary.json").string(), summary_, ctx);
    FeatureCounts features;
    {
      std::lock_guard<std::mutex> lock(records_mutex_);
      features = features_;
    }
    write_run_report((fs::path(write_dir_) / "report.html").string(), summary_, ctx, settings_, records, est,
                     gt_aligned, features, compare_ate_, previews);
  }

  std::vector<AteRow> compare_ate_;
  LiveRun* live_ = nullptr;
  std::atomic<size_t> delivered_{0};  // live run: frames the sensor delivered
  std::mutex mapper_mutex_;           // real-time mode: the mesh stage, against a live run's save_now
  const Dataset& ds_;
  PinholeCamera cam_;
  const Settings& settings_;
  PipelineOptions o_;
  std::string out_;
  std::string write_dir_;  // where write_outputs() writes before the commit
  std::string atlas_dir_;  // final atlas pages during the run
  const std::atomic<bool>* stop_;
  EnhanceOptions enhance_opts_;
  std::unique_ptr<StereoDepth> stereo_;  // null: the dataset's depth
  std::vector<double> stereo_ms_;        // per frame; under records_mutex_
  std::unique_ptr<Enhancer> enhancer_;
  TrackImageMaker track_image_;
  Tracker tracker_;
  MeshMapper mapper_;
  MapSizeCounter map_size_;  // threaded modes: owned by the background thread until it is joined
  BoundedQueue<BackgroundJob>* background_jobs_ = nullptr;  // threaded modes: feeds that thread
  std::map<int, Pose> kf_poses_;       // the mesh stage's keyframe poses
  std::map<int, Pose> snapshot_poses_;  // overlapped mode, tracking stage: the last ones attached to a job
  size_t seen_loop_events_ = 0;  // tracking thread
  bool loop_pending_ = false;    // tracking thread: a closure not yet passed to the mesh stage
  std::mutex records_mutex_;
  std::vector<FrameRecord> records_;
  std::vector<MappingFrameStats> map_stats_;
  std::optional<StampedPose> last_tracked_;  // tracking thread only
  FeatureCounts features_;
  RunSummary summary_;
  std::atomic<int> keyframes_since_save_{0};
  std::atomic<size_t> mesh_vertices_{0};
  std::atomic<TrackingState> last_state_{TrackingState::kNotInitialized};  // for progress()  // published by the mapping stage after each integrate
  std::atomic<size_t> skipped_{0};
  std::string first_skip_message_;  // written by the one loading thread, read after it is joined
  struct Failure {
    int frame;
    std::string message;
    std::exception_ptr exception;
  };
  std::mutex failure_mutex_;
  std::optional<Failure> failure_;  // the first failure of any stage
  std::atomic<bool> aborting_{false};
  // Real-time mode: the enhancement stage failed, so the player stops.
  std::atomic<bool> input_ended_{false};
  std::unique_ptr<Progress> progress_;  // run(): the frames of the range
};

}  // namespace

RunSummary run_pipeline(const Dataset& dataset, const PinholeCamera& camera, const Settings& settings,
                        const PipelineOptions& options, const std::string& out_dir, const std::atomic<bool>* stop,
                        const std::vector<AteRow>& compare_ate) {
  options.check();
  Runner runner(dataset, camera, settings, options, out_dir, stop, compare_ate);
  RunSummary s = runner.run();
  s.out_dir = out_dir;
  return s;
}

namespace {

// The dataset a live run reports on: no frames, no ground truth.
class LiveDataset final : public Dataset {
 public:
  std::string format() const override { return "live"; }
  std::string root() const override { return "live"; }
  size_t size() const override { return 0; }
  double stamp_s(size_t) const override { throw InternalError("a live run has no dataset stamps"); }
  RgbdFrame load(size_t) const override { throw InternalError("a live run has no dataset frames"); }
  std::optional<Trajectory> ground_truth() const override { return std::nullopt; }
  std::string color_relpath(size_t) const override { return ""; }
};

}  // namespace

RunSummary run_pipeline_live(LiveRun& live, const PinholeCamera& camera, const Settings& settings,
                             const PipelineOptions& options, const std::string& out_dir,
                             const std::atomic<bool>* stop) {
  PipelineOptions o = options;
  o.realtime = true;
  o.check();
  static const LiveDataset kLive;
  Runner runner(kLive, camera, settings, o, out_dir, stop, {}, &live);
  RunSummary s = runner.run();
  s.out_dir = out_dir;
  return s;
}

std::optional<AteRow> ate_row(const RunSummary& r) {
  if (!r.ate) return std::nullopt;
  const auto& s = r.ate->stats;
  return AteRow{r.enhance_method, s.mean, s.median, s.rmse, s.std, s.min, s.max, r.ate->matched};
}

std::string format_summary(const RunSummary& s) {
  std::string out;
  out += fmt::format("  enhancement      {}\n", s.enhance_method);
  out += fmt::format("  frames           {} ({} tracked, {} lost{}{}{})\n", s.frames, s.tracked, s.lost,
                     s.dropped ? fmt::format(", {} dropped before tracking", s.dropped) : "",
                     s.skipped ? fmt::format(", {} skipped as bad", s.skipped) : "",
                     s.interrupted ? ", interrupted" : "");
  out += fmt::format("  keyframes        {}\n", s.keyframes);
  out += fmt::format("  map inliers      {:.0f} median per tracked frame\n", s.median_inliers);
  out += fmt::format("  mesh             {} vertices, {} triangles\n", s.vertices, s.triangles);
  if (s.map_dropped) out += fmt::format("  meshing          {} tracked frames not meshed (mesh stage behind)\n", s.map_dropped);
  out += fmt::format("  latency          {:.1f} ms median, {:.1f} ms p99 (frame arrival to pose)\n", s.median_latency_ms,
                     s.p99_latency_ms);
  out += fmt::format("  median ms/frame  enhance {:.2f}  track {:.2f}  map {:.2f}  total {:.2f}\n", s.median_enhance_ms,
                     s.median_track_ms, s.median_map_ms, s.median_total_ms);
  if (s.median_stereo_ms > 0)
    out += fmt::format("  stereo depth     {:.2f} ms median per frame (part of enhance)\n", s.median_stereo_ms);
  if (s.ate)
    out += fmt::format("  ATE (SE3)        rmse {:.4f} m  mean {:.4f}  median {:.4f}  ({} poses)\n", s.ate->stats.rmse,
                       s.ate->stats.mean, s.ate->stats.median, s.ate->matched);
  else
    out += "  ATE              n/a (no ground truth)\n";
  return out;
}

}  // namespace seamesh
