// `seamesh track DATASET --settings FILE --out DIR`: RGB-D tracking alone.
// Writes trajectory.tum (every tracked frame, through its reference keyframe
// after the last BA), keyframes.tum, tracking.csv (one row per frame, lost
// frames included with their state and reason) and settings.yaml (effective).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>

#include "command.h"
#include "run_common.h"
#include "seamesh/core/atomic_file.h"
#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/core/settings.h"
#include "seamesh/core/stats.h"
#include "seamesh/eval/ate.h"
#include "seamesh/io/dataset.h"
#include "seamesh/io/trajectory_io.h"
#include "seamesh/pipeline/pipeline_options.h"
#include "seamesh/pipeline/run_outputs.h"
#include "seamesh/pipeline/settings_reference.h"
#include "seamesh/tracking/tracker.h"

namespace seamesh::cli {
namespace {

struct TrackArgs {
  std::string dataset, settings, out, frames, format;
  std::vector<std::string> overrides;
  bool realtime = false;
  int max_frames = 0;
};

void run_track(const TrackArgs& a) {
  // The same dataset options as `run`: --settings (default DATASET/settings.yaml),
  // --set, --format and --frames, checked before anything is written.
  Settings s = load_run_settings(a.settings, a.dataset);
  for (const auto& kv : a.overrides) apply_set_override(s, kv);
  if (!a.format.empty()) s.set("Dataset.format", a.format);
  if (a.max_frames > 0) {
    spdlog::warn("--max-frames is deprecated; use --frames 0:{}", a.max_frames);
    if (a.frames.empty()) s.set("Pipeline.last_frame", std::to_string(a.max_frames));
  }
  if (!a.frames.empty()) apply_frame_range(s, a.frames);
  const PinholeCamera cam = read_camera(s);
  const TrackingOptions topt = read_tracking_options(s);
  const PipelineOptions range = read_pipeline_options(s);
  auto ds = open_dataset(a.dataset, read_dataset_options(s));
  if (!ds->has_depth())
    throw Error(fmt::format("dataset '{}' ({} layout) is a stereo pair without depth: `seamesh track` reads depth "
                            "from the dataset; `seamesh run` computes it from the pair",
                            a.dataset, ds->format()));
  ensure_directory(a.out);
  s.write_effective(a.out + "/settings.yaml");
  spdlog::info("track: {} frames, camera {}, {} features, {} mode", ds->size(), cam.describe(), topt.orb.n_features,
               a.realtime ? "real-time" : "sequential");
  report_unused_keys(s, "track");

  Tracker tracker(cam, topt, a.realtime);
  std::vector<FrameRecord> records;  // tracking.csv, in the same columns as run's
  const size_t first = std::min<size_t>(range.first_frame, ds->size());
  const size_t last = range.last_frame < 0 ? ds->size() : std::min<size_t>(range.last_frame, ds->size());
  const size_t n = last > first ? last - first : 0;
  if (n == 0) throw Error(fmt::format("track: no frames in [{}, {}) of '{}' ({} frames)", first, last, a.dataset, ds->size()));
  int not_ok = 0;
  std::vector<double> times;
  for (size_t i = first; i < last; ++i) {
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
  }
  tracker.shutdown();  // also the final global BA, which moves every frame through its keyframe
  if (const auto g = tracker.global_ba_stats(); g.keyframes > 0)
    spdlog::info("track: global BA over {} keyframes, {} points, {} observations ({} outliers), mean chi2 {:.2f}, {:.0f} ms",
                 g.keyframes, g.points, g.observations, g.outliers, g.mean_chi2_after, g.solve_ms);
  write_tracking_csv(a.out + "/tracking.csv", records, "raw");  // the tracker converts the colour image itself
  const Trajectory traj = tracker.trajectory();
  write_tum(a.out + "/trajectory.tum", traj);
  write_tum(a.out + "/keyframes.tum", tracker.keyframe_trajectory());
  spdlog::info("track: {} of {} frames tracked, {} keyframes ({} live), median {:.2f} ms/frame; wrote {}", n - not_ok,
               n, tracker.keyframe_poses().size(), tracker.num_keyframes(), median(times), a.out);
  if (auto gt = ds->ground_truth(); gt && traj.size() >= 3) {
    try {
      const AteResult ate = compute_ate(traj, *gt, AteOptions{});
      spdlog::info("track: ATE RMSE {:.4f} m over {} poses (SE(3), 0.01 s association)", ate.stats.rmse, ate.matched);
    } catch (const Error& e) {
      spdlog::warn("track: no ATE: {}", e.what());
    }
  }
}

const Registrar kRegistrar(45, [](CLI::App& app) {
  auto args = std::make_shared<TrackArgs>();
  CLI::App* c = app.add_subcommand("track", "RGB-D SLAM tracking only: trajectory.tum, keyframes.tum, tracking.csv");
  c->add_option("DATASET", args->dataset, "Dataset folder (TUM, ICL-NUIM, FLSea, folder)")->required();
  c->add_option("--settings", args->settings, "Settings file (ORB-SLAM2 style); default: DATASET/settings.yaml")
      ->check(CLI::ExistingFile);
  c->add_option("--out", args->out, "Output folder")->required();
  c->add_option("--frames", args->frames, "Frame range A:B (B exclusive; either may be empty), as in run");
  c->add_option("--format", args->format, "Dataset layout: auto, tum, icl, flsea, folder (overrides Dataset.format)");
  c->add_option("--set", args->overrides, "Override a setting: KEY=VALUE (repeatable)");
  c->add_flag("--realtime", args->realtime, "Local mapping in its own thread (default: sequential, deterministic)");
  c->add_option("--max-frames", args->max_frames, "Deprecated: --frames 0:N");
  c->callback([args] { run_track(*args); });
});

}  // namespace
}  // namespace seamesh::cli
