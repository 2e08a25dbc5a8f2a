#pragma once
// Reads the camera from ORB-SLAM2 (`Camera.*`) or ORB-SLAM3 (`Camera1.*`) keys.
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/option_table.h"
#include "seamesh/core/settings.h"

namespace seamesh {

// Required: fx fy cx cy width height (ORB-SLAM3 uses Camera.width/height for
// both). Optional: k1 k2 p1 p2 k3 (default 0).
//
// Negative fy (ICL-NUIM publishes fy = -480) describes a y-up image, i.e. a
// left-handed camera frame. Used as is it mirrors the whole reconstruction and
// trajectory, which no rigid alignment can undo. seamesh keeps every camera
// frame right-handed: it takes |fy| (and |fx|), logs a warning, and records
// the change in the effective settings (Camera.handedness_fixed: 1). The
// images of the TUM-compatible ICL-NUIM archives are stored top row first, so
// |fy| is the correct pinhole model for them.
// Throws SettingsError naming the key when one is missing or out of range.
PinholeCamera read_camera(const Settings& s);

// Whether `s` gives the camera's intrinsics (Camera.* or Camera1.*).
bool has_camera(const Settings& s);

// Sets Camera.fx fy cx cy width height (and k1 k2 p1 p2 k3) to `cam`'s, so
// that read_camera gives it back (a camera found elsewhere than in the
// settings, recorded in the run's effective settings).
void set_camera(Settings* s, const PinholeCamera& cam);

// The sensor's timing, which every stage uses the same way.
struct CameraTiming {
  // Nominal frame rate, Hz; 0 = not given (the stamps alone time the frames).
  double fps = 0.0;
  // Row-to-row exposure delay of the colour camera, s; 0 = global shutter.
  double rolling_shutter_line_s = 0.0;
};
CameraTiming read_camera_timing(const Settings& s);

// The camera keys' declarations, for `seamesh settings`.
std::vector<OptionDoc> camera_option_docs();

}  // namespace seamesh
