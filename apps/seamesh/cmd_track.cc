// `seamesh track DATASET --out DIR`: RGB-D tracking alone. Writes
// trajectory.tum (every tracked frame, through its reference keyframe after
// the last BA), keyframes.tum, tracking.csv (one row per frame, lost frames
// included with their state and reason), settings.yaml (effective),
// summary.json and report.html.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>

#include "command.h"
#include "dataset_args.h"
#include "interrupt.h"
#include "run_common.h"
#include "seamesh/core/atomic_file.h"
#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/core/settings.h"
#include "seamesh/core/stats.h"
#include "seamesh/core/timer.h"
#include "seamesh/eval/ate.h"
#include "seamesh/io/dataset.h"
#include "seamesh/io/trajectory_io.h"
#include "seamesh/pipeline/pipeline_options.h"
#include "seamesh/pipeline/progress.h"
#include "seamesh/pipeline/provenance_json.h"
#include "seamesh/pipeline/run_outputs.h"
#include "seamesh/pipeline/settings_reference.h"
#include "seamesh/report/report.h"
#include "seamesh/tracking/tracker.h"

namespace seamesh::cli {
namespace {

struct TrackArgs {
  DatasetArgs d;  // DATASET and the shared dataset options
  bool realtime = false;
  int max_frames = 0;
};

void run_track(const TrackArgs& a) {
  // The same dataset options as `run`, checked before anything is written.
  check_out_folder(a.d.out, a.d.overwrite, a.d.dataset);
  Settings s = dataset_settings(a.d);
  if (a.max_frames > 0) {
    spdlog::warn("--max-frames is deprecated; use --frames 0:{}", a.max_frames);
    if (a.d.frames.empty()) s.set("Pipeline.last_frame", std::to_string(a.max_frames));
  }
  const PinholeCamera cam = read_camera(s);
  const TrackingOptions topt = read_tracking_options(s);
  const PipelineOptions po = read_pipeline_options(s);
  auto ds = open_dataset(a.d.dataset, read_dataset_options(s));
  if (!ds->has_depth())
    throw Error(fmt::format("dataset '{}' ({} layout) is a stereo pair without depth: `seamesh track` reads depth "
                            "from the dataset; `seamesh run` computes it from the pair",
                            a.d.dataset, ds->format()));
  const auto [first, last] = frame_range(s, ds->size(), "track", a.d.dataset);
  const size_t n = last - first;
  const std::string out = a.d.out;
  prepare_out_folder(out, a.d.overwrite, a.d.dataset);
  s.write_effective(out + "/settings.yaml");
  spdlog::info("track: {} frames, camera {}, {} features, {} mode", n, cam.describe(), topt.orb.n_features,
               a.realtime ? "real-time" : "sequential");
  report_unused_keys(s, "track");

  Tracker tracker(cam, topt, a.realtime);
  std::vector<FrameRecord> records;  // tracking.csv, in the same columns as run's
  int not_ok = 0;
  std::vector<double> times;
  Stopwatch wall;
  Progress progress("track", n);
  // Ctrl-C: stop at the next frame and write the outputs of the frames so far.
  const StopOnSignal on_signal;
  bool interrupted = false;
  for (size_t i = first; i < last; ++i) {
    if (stop_flag()->load()) {
      interrupted = true;
      spdlog::warn("track: interrupted at frame {}: writing the outputs of the {} frames tracked", i, i - first);
      break;
    }
    const RgbdFrame f = ds->load(i);
    const TrackResult r = tracker.track(f);
    if (r.state != TrackingState::kOk) {
      ++not_ok;
      spdlog::warn("frame {} ({:.6f}): {}: {}", i, f.stamp_s, to_string(r.state), r.reason);
    }
    times.push_back(r.track_ms);
    FrameRecord rec;
    rec.frame = static_cast<int>(i);
    rec.stamp_s = f.stamp_s;
    record_track_result(r, &rec);
    records.push_back(rec);
    progress.update(i - first + 1, fmt::format("{}  keyframes {}", to_string(r.state), tracker.num_keyframes()));
  }
  progress.finish();
  const size_t done = records.size();
  tracker.shutdown();  // also the final global BA, which moves every frame through its keyframe
  if (const auto g = tracker.global_ba_stats(); g.keyframes > 0)
    spdlog::info("track: global BA over {} keyframes, {} points, {} observations ({} outliers), mean chi2 {:.2f}, {:.0f} ms",
                 g.keyframes, g.points, g.observations, g.outliers, g.mean_chi2_after, g.solve_ms);
  write_tracking_csv(out + "/tracking.csv", records, "raw");  // the tracker converts the colour image itself
  const Trajectory traj = tracker.trajectory();
  write_tum(out + "/trajectory.tum", traj);
  write_tum(out + "/keyframes.tum", tracker.keyframe_trajectory());
  spdlog::info("track: {} of {} frames tracked, {} keyframes ({} live), median {:.2f} ms/frame; wrote {}", done - not_ok,
               done, tracker.keyframe_poses().size(), tracker.num_keyframes(), median(times), out);
  std::optional<AteResult> ate;
  Trajectory gt_aligned;
  if (auto gt = ds->ground_truth(); gt && traj.size() >= 3) {
    try {
      ate = compute_ate(traj, *gt, AteOptions{});
      gt_aligned = ground_truth_in_estimate_world(traj, *gt, *ate);
      spdlog::info("track: ATE RMSE {:.4f} m over {} poses (SE(3), 0.01 s association)", ate->stats.rmse, ate->matched);
    } catch (const Error& e) {
      spdlog::warn("track: no ATE: {}", e.what());
    }
  }
  // summary.json: run's provenance block and the counts that apply to tracking alone.
  nlohmann::json j;
  j["command"] = "track";
  j["provenance"] = provenance_json(s.source());
  j["frame_range"] = {{"first", po.first_frame},
                      {"last", po.last_frame < 0 ? nlohmann::json(nullptr) : nlohmann::json(po.last_frame)}};
  j["dataset"] = ds->root();
  j["format"] = ds->format();
  j["mode"] = a.realtime ? "realtime" : "sequential";
  j["camera"] = {{"width", cam.width()}, {"height", cam.height()}, {"fx", cam.fx()},
                 {"fy", cam.fy()},       {"cx", cam.cx()},         {"cy", cam.cy()}};
  j["frames"] = n;
  j["processed"] = done;
  j["tracked"] = done - not_ok;
  j["interrupted"] = interrupted;
  j["keyframes"] = tracker.num_keyframes();
  j["median_ms"] = {{"track", median(times)}};
  j["wall_s"] = wall.elapsed_ms() / 1000.0;
  if (ate)
    j["ate"] = {{"rmse", ate->stats.rmse}, {"mean", ate->stats.mean}, {"median", ate->stats.median},
                {"max", ate->stats.max},   {"matched", ate->matched}, {"align", "se3"}};
  else
    j["ate"] = nullptr;
  write_file_atomic(out + "/summary.json", j.dump(2) + "\n");

  // report.html: the summary, tracking times, and the trajectory against the ground truth.
  ReportData d;
  d.title = fmt::format("seamesh track: {}", std::filesystem::path(ds->root()).filename().string());
  d.dataset = ds->root();
  d.settings_text = s.effective_yaml();
  d.summary = {{"frames", std::to_string(done)},
               {"tracked", std::to_string(done - not_ok)},
               {"keyframes", std::to_string(tracker.num_keyframes())},
               {"mode", a.realtime ? "real-time (local mapping threaded)" : "sequential"},
               {"median track ms/frame", fmt::format("{:.2f}", median(times))}};
  for (const auto& r : records) d.timings.push_back({r.frame, r.stamp_s, 0.0, r.track_ms + r.local_mapping_ms, 0.0, r.rss_mb});
  d.estimate = traj;
  d.ground_truth = gt_aligned;
  if (ate) {
    const auto& st = ate->stats;
    d.ate.push_back(AteRow{"track", st.mean, st.median, st.rmse, st.std, st.min, st.max, ate->matched});
  }
  write_report_html(out + "/report.html", d);
  if (interrupted) throw ExitRequest{kExitInterrupted};
}

const Registrar kRegistrar(45, [](CLI::App& app) {
  auto args = std::make_shared<TrackArgs>();
  CLI::App* c = app.add_subcommand("track", "RGB-D SLAM tracking only: trajectory.tum, keyframes.tum, tracking.csv");
  c->add_option("DATASET", args->d.dataset, "Dataset folder (TUM, ICL-NUIM, FLSea, folder)")->required();
  add_dataset_options(c, args->d, kOptSettings | kOptSet | kOptFormat | kOptFrames | kOptOut);
  c->add_flag("--realtime", args->realtime, "Local mapping in its own thread (default: sequential, deterministic)");
  c->add_option("--max-frames", args->max_frames, "Deprecated: --frames 0:N");
  c->callback([args] { run_track(*args); });
});

}  // namespace
}  // namespace seamesh::cli
