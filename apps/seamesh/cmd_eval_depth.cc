// `seamesh eval depth`: stereo depth against the dataset's true depth.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>

#include "command.h"
#include "dataset_args.h"
#include "run_common.h"
#include "seamesh/core/atomic_file.h"
#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/core/stats.h"
#include "seamesh/core/timer.h"
#include "seamesh/eval/depth_error.h"
#include "seamesh/io/dataset.h"
#include "seamesh/pipeline/pipeline_options.h"
#include "seamesh/pipeline/settings_reference.h"
#include "seamesh/pipeline/stereo_stage.h"
#include "seamesh/water/enhancer.h"

namespace seamesh::cli {
namespace {

struct DepthArgs {
  DatasetArgs d;  // DATASET and the shared dataset options
  std::string json, enhance;
  int every = 1, threads = 0;
};

const Registrar kRegistrar(21, [](CLI::App& app) {
  CLI::App* eval = eval_subcommand(app);
  auto a = std::make_shared<DepthArgs>();
  CLI::App* c = eval->add_subcommand(
      "depth", "Stereo depth against the dataset's true depth: pixels off by > 1 px disparity and > 5 % of depth");
  c->add_option("DATASET", a->d.dataset, "A stereo dataset with depth (seamesh synth --stereo, or stereo with depth/)")
      ->required();
  add_dataset_options(c, a->d, kOptSettings | kOptSet | kOptFormat | kOptFrames);
  c->add_option("--every", a->every, "Evaluate every K-th frame")->check(CLI::PositiveNumber)->capture_default_str();
  c->add_option("--enhance", a->enhance,
                "Enhance both images first with this depth-free method (classic, none, onnx:FILE), one enhancer per "
                "camera; default: the pair as loaded");
  c->add_option("--threads", a->threads, "OpenCV threads for the matcher (0 = OpenCV's default)")->capture_default_str();
  c->add_option("--json", a->json, "Also write the figures to this JSON file");
  c->callback([a] {
    Settings s = dataset_settings(a->d);
    s.set("StereoDepth.enable", "on");
    const auto ds = open_dataset(a->d.dataset, read_dataset_options(s));
    if (!ds->has_right() || !ds->has_depth())
      throw Error(fmt::format("eval depth: dataset '{}' ({} layout) needs right images and true depth", a->d.dataset,
                              ds->format()));
    complete_stereo_camera_from_dataset(*ds, &s);
    const PinholeCamera cam = read_camera(s);
    const auto stereo = make_stereo_stage(*ds, cam, s);
    std::unique_ptr<Enhancer> enh_left, enh_right;
    if (!a->enhance.empty()) {
      EnhanceOptions eo = read_enhance_options(s);
      eo.method = a->enhance;
      enh_left = make_enhancer(eo);
      if (enh_left->needs_depth())
        throw Error(fmt::format("eval depth: --enhance {} needs depth, which is what is being estimated", a->enhance));
      enh_right = make_enhancer(eo);
    }
    const PipelineOptions po = read_pipeline_options(s);  // the frame range only
    const int first = po.first_frame;
    const size_t last = po.last_frame < 0 ? ds->size() : std::min(ds->size(), (size_t)po.last_frame);
    report_unused_keys(s, "eval depth");
    if (a->threads > 0) cv::setNumThreads(a->threads);
    DepthErrorAccumulator acc(stereo->bf());
    std::vector<double> ms;
    for (size_t i = (size_t)first; i < last; i += (size_t)a->every) {
      RgbdFrame f = ds->load(i);
      if (enh_left) {
        f.color = enh_left->enhance(f.color, cv::Mat());
        f.right = enh_right->enhance(f.right, cv::Mat());
      }
      Stopwatch sw;
      const StereoDepthResult r = stereo->compute(f.color, f.right);
      ms.push_back(sw.elapsed_ms());
      acc.add(r.depth_m, f.depth_m);
    }
    if (ms.empty()) throw Error(fmt::format("eval depth: frame range [{}, {}) of '{}' holds no frame", first, last, a->d.dataset));
    const DepthErrorStats st = acc.stats();
    std::cout << fmt::format("eval depth: {} frames of {} ({}), bf {:.3f} px m\n", ms.size(), a->d.dataset,
                             a->enhance.empty() ? "pair as loaded" : "enhanced: " + a->enhance, stereo->bf());
    std::cout << fmt::format("  density          {:.1f} % of the pixels with true depth have an estimate\n",
                             100 * st.density);
    std::cout << fmt::format("  > 1 px disparity {:.2f} % of them\n", 100 * st.bad_1px);
    std::cout << fmt::format("  > 5 % of depth   {:.2f} % of them (within 5 %: {:.2f} %)\n", 100 * st.bad_5pct,
                             100 * (1 - st.bad_5pct));
    std::cout << fmt::format("  median error     {:.4f} m, {:.3f} px disparity\n", st.median_abs_m, st.median_disp_px);
    std::cout << fmt::format("  stereo depth     {:.2f} ms median per frame ({} OpenCV threads)\n", median(ms),
                             cv::getNumThreads());
    if (!a->json.empty()) {
      nlohmann::json j = {{"dataset", a->d.dataset},        {"frames", ms.size()},
                          {"density", st.density},        {"bad_1px", st.bad_1px},
                          {"bad_5pct", st.bad_5pct},      {"median_abs_m", st.median_abs_m},
                          {"median_disp_px", st.median_disp_px}, {"median_ms", median(ms)},
                          {"threads", cv::getNumThreads()}, {"enhance", a->enhance}};
      write_file_atomic(a->json, j.dump(2) + "\n");
    }
  });
});

}  // namespace
}  // namespace seamesh::cli
