// `seamesh run`: the whole system on a dataset.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <iostream>

#include "command.h"
#include "dataset_args.h"
#include "run_common.h"
#include "seamesh/pipeline/settings_reference.h"
#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/pipeline/pipeline.h"

namespace fs = std::filesystem;

namespace seamesh::cli {
namespace {

struct RunArgs {
  DatasetArgs d;  // DATASET and the shared dataset options
  std::string on_bad_frame;
  std::string rgb_topic, depth_topic, right_topic, camera_info_topic, gt_topic;
  bool realtime = false;
  int save_every = -1;
  double rate = 0;
  int drop_every = -1;
};

const Registrar kRegistrar(50, [](CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* run = app.add_subcommand("run", "Run the whole system (enhance, track, mesh) on an RGB-D dataset");
  run->add_option("DATASET", a->d.dataset,
                  "Dataset folder (TUM, ICL-NUIM, FLSea, plain folder, or stereo: EuRoC, left/ + right/), or a ROS 1 bag file")
      ->required();
  add_dataset_options(run, a->d, kOptAll);
  run->add_flag("--realtime", a->realtime, "Real-time mode: threaded stages, bounded queues, frames dropped when behind");
  run->add_option("--rate", a->rate,
                  "Real-time mode: play the recording R times faster than recorded, standing in for a slower "
                  "computer (overrides Pipeline.rate, default 1)")
      ->check(CLI::Range(1e-3, 100.0));
  run->add_option("--drop-every", a->drop_every,
                  "Drop every K-th frame before tracking, in either mode (a test hook; overrides Pipeline.drop_every)");
  run->add_option("--save-every", a->save_every,
                  "Also write the map every K keyframes (overrides Output.save_every_keyframes; map's "
                  "--save-every-frames counts frames, as it has no keyframes)");
  run->add_option("--rgb-topic", a->rgb_topic, "Bag: the colour topic (overrides Dataset.rgb_topic)");
  run->add_option("--depth-topic", a->depth_topic, "Bag: the depth topic (overrides Dataset.depth_topic)");
  run->add_option("--right-topic", a->right_topic, "Bag, stereo: the right image topic (overrides Dataset.right_topic)");
  run->add_option("--camera-info-topic", a->camera_info_topic,
                  "Bag: the CameraInfo topic, read when the settings give no camera (overrides Dataset.camera_info_topic)");
  run->add_option("--gt-topic", a->gt_topic,
                  "Bag: ground truth from a PoseStamped, Odometry or /tf topic (overrides Dataset.gt_topic)");
  run->add_option("--on-bad-frame", a->on_bad_frame,
                  "A frame that cannot be loaded or fails the checks: stop (write the outputs of the frames before it, "
                  "then fail) or skip (warn, count it in the summary, go on); overrides Pipeline.on_bad_frame, "
                  "default stop")
      ->check(CLI::IsMember(std::vector<std::string>{"stop", "skip"}));
  run->callback([a] {
    check_out_folder(a->d.out, a->d.overwrite, a->d.dataset);
    Settings s = dataset_settings(a->d);
    if (a->realtime) s.set("Pipeline.realtime", "1");
    if (a->rate > 0) s.set("Pipeline.rate", fmt::format("{}", a->rate));
    if (a->drop_every >= 0) s.set("Pipeline.drop_every", std::to_string(a->drop_every));
    if (a->save_every >= 0) s.set("Output.save_every_keyframes", std::to_string(a->save_every));
    if (!a->rgb_topic.empty()) s.set("Dataset.rgb_topic", a->rgb_topic);
    if (!a->depth_topic.empty()) s.set("Dataset.depth_topic", a->depth_topic);
    if (!a->right_topic.empty()) s.set("Dataset.right_topic", a->right_topic);
    if (!a->camera_info_topic.empty()) s.set("Dataset.camera_info_topic", a->camera_info_topic);
    if (!a->gt_topic.empty()) s.set("Dataset.gt_topic", a->gt_topic);
    if (!a->on_bad_frame.empty()) s.set("Pipeline.on_bad_frame", a->on_bad_frame);
    const RunSummary r = run_dataset(a->d.dataset, s, a->d.out, {}, a->d.overwrite);
    std::cout << "seamesh run: " << (r.interrupted ? "interrupted, partial output" : "done") << " -> " << r.out_dir
              << "\n"
              << format_summary(r);
    std::cout << fmt::format("  open             {}/report.html, or: seamesh view {}\n", r.out_dir, r.out_dir);
    if (r.interrupted) throw ExitRequest{kExitInterrupted};
  });
});

}  // namespace
}  // namespace seamesh::cli
