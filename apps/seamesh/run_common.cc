#include "run_common.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>

#include "command.h"
#include "dataset_args.h"
#include "interrupt.h"
#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/io/dataset.h"
#include "seamesh/pipeline/settings_reference.h"
#include "seamesh/pipeline/stereo_stage.h"
#include "seamesh/water/enhancer.h"

namespace fs = std::filesystem;

namespace seamesh::cli {

Settings load_run_settings(const std::string& settings_path, const std::string& dataset) {
  if (!settings_path.empty()) return Settings::load(settings_path);
  const fs::path beside = fs::path(dataset) / "settings.yaml";
  if (fs::exists(beside)) {
    spdlog::info("using the dataset's settings file {}", beside.string());
    return Settings::load(beside.string());
  }
  return Settings();
}


void apply_frame_range(Settings& s, const std::string& range) {
  const auto colon = range.find(':');
  if (colon == std::string::npos) throw Error(fmt::format("--frames '{}': expected A:B", range));
  const std::string a = range.substr(0, colon), b = range.substr(colon + 1);
  auto num = [&](const std::string& x) {
    try {
      size_t pos = 0;
      const int v = std::stoi(x, &pos);
      if (pos != x.size() || v < 0) throw std::invalid_argument("bad");
      return v;
    } catch (const std::exception&) {
      throw Error(fmt::format("--frames '{}': '{}' is not a frame number", range, x));
    }
  };
  if (!a.empty()) s.set("Pipeline.first_frame", std::to_string(num(a)));
  if (!b.empty()) s.set("Pipeline.last_frame", std::to_string(num(b)));
}

RunSummary run_dataset(const std::string& dataset, const Settings& s, const std::string& out_dir,
                       const std::vector<AteRow>& compare_ate, bool overwrite) {
  const DatasetOptions dopt = read_dataset_options(s);
  const auto ds = open_dataset(dataset, dopt);
  Settings settings = s;
  complete_stereo_camera_from_dataset(*ds, &settings);
  PinholeCamera cam;
  if (has_camera(settings)) {
    cam = read_camera(settings);
  } else if (ds->default_camera()) {
    cam = *ds->default_camera();
    spdlog::info("camera: {}", ds->format() == "bag" ? "the bag's CameraInfo" : "the " + ds->format() + " format's published intrinsics");
  } else {
    throw SettingsError(fmt::format("dataset '{}' ({} layout) needs a camera: pass --settings FILE with Camera.fx/fy/cx/cy/"
                                    "width/height (see settings/ for examples)",
                                    dataset, ds->format()));
  }
  spdlog::info("camera: {}", cam.describe());
  // `seamesh run` keeps both textures by default, for the viewer's enhanced/raw
  // toggle; without enhancement they would be the same, so it keeps one.
  if (!settings.has("Mapping.texture_source"))
    settings.set("Mapping.texture_source", read_enhance_options(settings).method == "none" ? "enhanced" : "both");
  const PipelineOptions po = read_pipeline_options(settings);
  // Every setting is checked (on a copy: the original still tells which keys
  // the run used) before the output folder is touched.
  check_all_settings(Settings(settings));
  prepare_out_folder(out_dir, overwrite, dataset);
  // The first signal stops the run at the next frame, which then writes
  // the outputs of the frames so far; a second exits (interrupt.h).
  StopOnSignal on_signal;
  return run_pipeline(*ds, cam, settings, po, out_dir, stop_flag(), compare_ate);
}

}  // namespace seamesh::cli
