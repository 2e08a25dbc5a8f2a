#include "seamesh/pipeline/stereo_stage.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>

#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/stereo/rectification.h"
#include "seamesh/tracking/tracker.h"

namespace fs = std::filesystem;

namespace seamesh {
namespace {

bool near(double a, double b, double rel) { return std::abs(a - b) <= rel * std::max(std::abs(a), std::abs(b)); }

std::optional<StereoCalibration> read_calibration(const StereoOptions& o, const PinholeCamera& cam, const Settings& s,
                                                  const Dataset& ds) {
  if (o.calibration.empty()) {
    if (auto c = read_orbslam_stereo_calibration(s)) return c;
    if (ds.format() == "euroc") {
      auto c = read_euroc_stereo_calibration(ds.root());
      if (c) spdlog::info("stereo calibration: the dataset's cam0/sensor.yaml and cam1/sensor.yaml");
      return c;
    }
    return std::nullopt;
  }
  fs::path p(o.calibration);
  if (p.is_relative() && !fs::exists(p)) p = fs::path(s.source()).parent_path() / p;
  return read_opencv_stereo_calibration(p.string(), cv::Size(cam.width(), cam.height()));
}

}  // namespace

void complete_stereo_camera_from_dataset(const Dataset& ds, Settings* s) {
  const StereoOptions o = read_stereo_options(*s);
  if (ds.format() != "euroc" || o.enable == "off" || !o.calibration.empty() || read_orbslam_stereo_calibration(*s))
    return;
  if (has_camera(*s) && has_camera_bf(*s)) return;
  const auto calib = read_euroc_stereo_calibration(ds.root());
  if (!calib) return;
  const PinholeCamera r = calib->rectified_camera();
  if (!has_camera(*s)) {
    set_camera(s, r);
    spdlog::info("camera: the rectified left camera of the dataset's sensor.yaml files ({})", r.describe());
  }
  if (!has_camera_bf(*s)) {
    set_camera_bf(s, calib->bf());
    spdlog::info("Camera.bf: {:.6f} px m, from the dataset's sensor.yaml files", calib->bf());
  }
}

std::unique_ptr<StereoDepth> make_stereo_stage(const Dataset& ds, const PinholeCamera& cam, const Settings& s) {
  const StereoOptions o = read_stereo_options(s);
  if (o.enable == "off" || (o.enable == "auto" && (!ds.has_right() || ds.has_depth()))) return nullptr;
  if (!ds.has_right())
    throw SettingsError(fmt::format("settings '{}': StereoDepth.enable is on but dataset '{}' ({} layout) has no right "
                                    "images",
                                    s.source(), ds.root(), ds.format()));
  const auto calib = read_calibration(o, cam, s, ds);
  // EuRoC ships raw, distorted images: matching them as if rectified gives wrong depth without an error.
  if (!calib && ds.format() == "euroc")
    throw SettingsError(fmt::format("settings '{}': dataset '{}' is EuRoC, whose images are not rectified, and has "
                                    "no cam0/sensor.yaml and cam1/sensor.yaml; give ORB-SLAM2's LEFT.* / RIGHT.* keys "
                                    "(its Examples/Stereo/EuRoC.yaml) or a StereoDepth.calibration file",
                                    s.source(), ds.root()));
  if (!has_camera_bf(s))
    throw SettingsError(fmt::format("settings '{}': stereo depth needs key 'Camera.bf' (baseline x fx of the "
                                    "rectified pair, px m, as in ORB-SLAM2's stereo settings)",
                                    s.source()));
  const double bf = read_tracking_options(s).bf;  // Camera.bf: the tracker's close/far logic reads it too
  if (calib) {
    const PinholeCamera r = calib->rectified_camera();
    if (!near(r.fx(), cam.fx(), 1e-3) || !near(r.fy(), cam.fy(), 1e-3) || std::abs(r.cx() - cam.cx()) > 0.5 ||
        std::abs(r.cy() - cam.cy()) > 0.5 || r.width() != cam.width() || r.height() != cam.height())
      throw SettingsError(fmt::format(
          "settings '{}': Camera.* must be the rectified left camera (fx {:.6f} fy {:.6f} cx {:.6f} cy {:.6f}, {}x{}), "
          "got {}",
          s.source(), r.fx(), r.fy(), r.cx(), r.cy(), r.width(), r.height(), cam.describe()));
    if (!near(bf, calib->bf(), 1e-3))
      throw SettingsError(fmt::format("settings '{}': key 'Camera.bf' is {} but the calibration's rectified pair has "
                                      "bf {:.6f}",
                                      s.source(), bf, calib->bf()));
  }
  spdlog::info("stereo depth: {} on {} pairs, bf {:.3f} px m, {} disparities from {}, matching at 1/{}", o.matcher,
               calib ? "raw (rectified once, maps cached)" : "rectified", bf, o.num_disparities, o.min_disparity,
               o.downscale);
  return std::make_unique<StereoDepth>(o, bf, calib);
}

}  // namespace seamesh
