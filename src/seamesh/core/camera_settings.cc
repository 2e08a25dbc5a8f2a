#include "seamesh/core/camera_settings.h"

#include <spdlog/spdlog.h>

#include <cmath>

#include "seamesh/core/error.h"

namespace seamesh {

PinholeCamera read_camera(const Settings& s) {
  const std::string prefix = s.has("Camera1.fx") ? "Camera1." : "Camera.";
  auto req = [&](const std::string& name) { return s.get_double(prefix + name, -1e7, 1e7); };
  auto opt = [&](const std::string& name) { return s.get_double_or(prefix + name, 0.0, -100, 100); };
  double fx = req("fx"), fy = req("fy");
  const double cx = req("cx"), cy = req("cy");
  // ORB-SLAM3 keeps the size under Camera.* even for Camera1 intrinsics.
  auto size_key = [&](const std::string& n) {
    return s.has(prefix + n) ? prefix + n : std::string("Camera.") + n;
  };
  const int width = s.get_int(size_key("width"), 1, 100000);
  const int height = s.get_int(size_key("height"), 1, 100000);
  std::array<double, 5> d{opt("k1"), opt("k2"), opt("p1"), opt("p2"), opt("k3")};
  // ORB-SLAM's colour-order flag. seamesh decodes images itself (always BGR
  // in memory), so the flag changes nothing; it is read so it is not reported unknown.
  s.get_bool_or("Camera.RGB", true);
  if (fx == 0 || fy == 0)
    throw SettingsError("settings '" + s.source() + "': key '" + prefix + (fx == 0 ? "fx" : "fy") +
                        "' must be non-zero");
  // Written by seamesh into effective settings after the fix below; reading
  // it back is harmless (the fix is idempotent).
  s.get_bool_or("Camera.handedness_fixed", false);
  if (fx < 0 || fy < 0) {
    spdlog::warn(
        "settings '{}': negative focal length ({}fx={}, fy={}) describes a mirrored (left-handed) "
        "camera; using |fx|, |fy| so the map and trajectory are not mirrored",
        s.source(), prefix, fx, fy);
    fx = std::abs(fx);
    fy = std::abs(fy);
    s.record("Camera.handedness_fixed", "1");
  }
  return PinholeCamera(width, height, fx, fy, cx, cy, d);
}

}  // namespace seamesh
