#include "seamesh/core/camera_settings.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

// The keys as read, before the handedness fix.
struct CameraKeys {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  bool rgb = true;
  bool handedness_fixed = false;
};

const OptionTable<CameraKeys>& intrinsics_table() {
  using C = CameraKeys;
  using R = OptionRange;
  static const OptionTable<CameraKeys> table = [] {
    OptionTable<C> t("Camera", "");
    const R focal = R::closed(-1e7, 1e7), centre = R::closed(-1e7, 1e7), size = R::closed(1, 100000),
            dist = R::closed(-100, 100);
    t.real("Camera.fx", &C::fx, focal, "px",
           "Focal length in x, non-zero. A negative value is replaced by its absolute value, with a warning "
           "(ICL-NUIM's published fy = -480 becomes 480).")
        .required()
        .rule("in [-1e7, 1e7], non-zero");
    t.real("Camera.fy", &C::fy, focal, "px", "Focal length in y, with the same rule as fx.")
        .required()
        .rule("in [-1e7, 1e7], non-zero");
    t.real("Camera.cx", &C::cx, centre, "px", "Principal point x.").required();
    t.real("Camera.cy", &C::cy, centre, "px", "Principal point y.").required();
    t.integer("Camera.width", &C::width, size, "px", "Image width.").required();
    t.integer("Camera.height", &C::height, size, "px", "Image height.").required();
    t.real("Camera.k1", &C::k1, dist, "-", "Radial distortion (OpenCV model).");
    t.real("Camera.k2", &C::k2, dist, "-", "Radial distortion.");
    t.real("Camera.p1", &C::p1, dist, "-", "Tangential distortion.");
    t.real("Camera.p2", &C::p2, dist, "-", "Tangential distortion.");
    t.real("Camera.k3", &C::k3, dist, "-", "Radial distortion.");
    t.flag("Camera.RGB", &C::rgb,
           "ORB-SLAM's colour-order flag, read so that it is not reported as unknown; it changes nothing, "
           "as images are always decoded as BGR.");
    t.flag("Camera.handedness_fixed", &C::handedness_fixed,
           "Written by seamesh into the effective settings when it made a negative focal length positive; "
           "read back without effect.");
    return t;
  }();
  return table;
}

const OptionTable<CameraTiming>& timing_table() {
  using T = CameraTiming;
  static const OptionTable<CameraTiming> table = [] {
    OptionTable<T> t("Camera", "");
    t.real("Camera.fps", &T::fps, OptionRange::closed(0, 1e4), "Hz",
           "Nominal frame rate; 0 = not given. The `folder` layout stamps frames index / fps (30 when not "
           "given). When given, the tracker's constant-velocity model counts the frame periods between two "
           "tracked frames with it, so a gap of dropped frames is bridged over the true time without the "
           "stamps' jitter; otherwise it uses the stamps.");
    t.real("Camera.rolling_shutter_line_s", &T::rolling_shutter_line_s, OptionRange::closed(-1e-3, 1e-3),
           "s per row",
           "Row-to-row exposure delay of the colour camera; 0 = global shutter. Tracking rotates keypoint "
           "rays to the middle row's instant; mapping lifts and textures each row at its own pose, and "
           "`eval map` renders the views the same way. The TUM settings use 3e-5 (Kinect v1).")
        .deprecated("Tracking.rolling_shutter_line_s")
        .deprecated("Mapping.rolling_shutter_line_s");
    return t;
  }();
  return table;
}

}  // namespace

bool has_camera(const Settings& s) { return s.has("Camera1.fx") || s.has("Camera.fx"); }

void set_camera(Settings* s, const PinholeCamera& cam) {
  const auto num = [](double v) { return fmt::format("{:.9g}", v); };
  s->set("Camera.fx", num(cam.fx()));
  s->set("Camera.fy", num(cam.fy()));
  s->set("Camera.cx", num(cam.cx()));
  s->set("Camera.cy", num(cam.cy()));
  s->set("Camera.width", std::to_string(cam.width()));
  s->set("Camera.height", std::to_string(cam.height()));
  const std::array<double, 5>& d = cam.distortion();  // k1 k2 p1 p2 k3
  s->set("Camera.k1", num(d[0]));
  s->set("Camera.k2", num(d[1]));
  s->set("Camera.p1", num(d[2]));
  s->set("Camera.p2", num(d[3]));
  s->set("Camera.k3", num(d[4]));
}

PinholeCamera read_camera(const Settings& s) {
  // ORB-SLAM3 keys: intrinsics all from Camera1.*, the size from Camera1.*
  // when given, else from Camera.*.
  const bool orbslam3 = s.has("Camera1.fx");
  const auto key_for = [&](const std::string& key) {
    if (!orbslam3) return key;
    const std::string alt = "Camera1." + key.substr(std::string("Camera.").size());
    const bool size_key = key == "Camera.width" || key == "Camera.height";
    if (key == "Camera.RGB" || key == "Camera.handedness_fixed") return key;
    return (!size_key || s.has(alt)) ? alt : key;
  };
  CameraKeys c = intrinsics_table().read(s, CameraKeys{}, key_for);
  const std::string prefix = orbslam3 ? "Camera1." : "Camera.";
  if (c.fx == 0 || c.fy == 0)
    throw SettingsError("settings '" + s.source() + "': key '" + prefix + (c.fx == 0 ? "fx" : "fy") +
                        "' must be non-zero");
  if (c.fx < 0 || c.fy < 0) {
    spdlog::warn(
        "settings '{}': negative focal length ({}fx={}, fy={}) describes a mirrored (left-handed) "
        "camera; using |fx|, |fy| so the map and trajectory are not mirrored",
        s.source(), prefix, c.fx, c.fy);
    c.fx = std::abs(c.fx);
    c.fy = std::abs(c.fy);
    s.record("Camera.handedness_fixed", "1");
  }
  return PinholeCamera(c.width, c.height, c.fx, c.fy, c.cx, c.cy, {c.k1, c.k2, c.p1, c.p2, c.k3});
}

CameraTiming read_camera_timing(const Settings& s) { return timing_table().read(s); }

std::vector<OptionDoc> camera_option_docs() {
  std::vector<OptionDoc> out = intrinsics_table().section().options;
  for (const auto& o : timing_table().section().options) out.push_back(o);
  return out;
}

}  // namespace seamesh
