#include "seamesh/pipeline/settings_reference.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <set>

#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/io/dataset.h"
#include "seamesh/mapping/mapping_options.h"
#include "seamesh/pipeline/pipeline_options.h"
#include "seamesh/stereo/rectification.h"
#include "seamesh/stereo/stereo_options.h"
#include "seamesh/synth/synth_options.h"
#include "seamesh/tracking/tracker.h"
#include "seamesh/water/enhancer.h"
#include "seamesh/water/track_image.h"

namespace seamesh {
namespace {

// ORB-SLAM2/3 keys that seamesh reads files with but has no use for.
const std::vector<std::string> kIgnoredOrbSlamPrefixes = {"Viewer.", "Camera2.", "Stereo.", "IMU.", "System.",
                                                           "LoopClosing.", "Atlas."};
const std::vector<std::string> kIgnoredOrbSlamKeys = {"File.version", "Camera.type", "Camera.newWidth",
                                                      "Camera.newHeight", "Camera.imageScale", "Camera.bFishEye"};

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

const std::set<std::string>& declared_keys() {
  static const std::set<std::string> keys = [] {
    std::set<std::string> k;
    for (const auto& sec : settings_reference())
      for (const auto& o : sec.options) {
        k.insert(o.key);
        for (const auto& old : o.deprecated_keys) k.insert(old);
      }
    return k;
  }();
  return keys;
}

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string did_you_mean(const std::string& key) {
  const std::string near = closest_key(key);
  return near.empty() ? "" : fmt::format(" (did you mean '{}'?)", near);
}

}  // namespace

bool is_known_key(const std::string& key) {
  if (declared_keys().count(key)) return true;
  if (starts_with(key, "Camera1.") && declared_keys().count("Camera." + key.substr(8))) return true;
  for (const auto& p : kIgnoredOrbSlamPrefixes)
    if (starts_with(key, p)) return true;
  return std::find(kIgnoredOrbSlamKeys.begin(), kIgnoredOrbSlamKeys.end(), key) != kIgnoredOrbSlamKeys.end();
}

std::string closest_key(const std::string& key) {
  std::string best;
  size_t best_d = std::string::npos;
  for (const auto& k : declared_keys()) {
    const size_t d = edit_distance(key, k);
    if (d < best_d) best_d = d, best = k;
  }
  // Only a plausible typo: a few edits, not most of the key.
  return best_d <= std::max<size_t>(3, key.size() / 4) ? best : "";
}

void report_unused_keys(const Settings& s, const std::string& command) {
  for (const auto& k : s.unused_keys()) {
    if (is_known_key(k))
      spdlog::debug("settings '{}': key '{}' is not used by seamesh {}", s.source(), k, command);
    else
      spdlog::warn("settings '{}': unknown key '{}' ignored{}", s.source(), k, did_you_mean(k));
  }
}

void apply_set_override(Settings& s, const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos || eq == 0) throw Error(fmt::format("--set '{}': expected KEY=VALUE", kv));
  const std::string key = kv.substr(0, eq);
  if (!is_known_key(key))
    throw Error(fmt::format("--set '{}': unknown key '{}'{}; `seamesh settings --defaults` lists every key", kv, key,
                            did_you_mean(key)));
  s.set(key, kv.substr(eq + 1));
}

std::vector<OptionSection> settings_reference() {
  OptionSection camera{
      "Camera and dataset",
      "The camera keys are read by `run`, `demo`, `track` and `map`; `DepthMapFactor`, `Dataset.*` and "
      "`Camera.fps` also by `degrade`, `enhance` and `eval image`. The intrinsics are required unless the "
      "dataset format has a published camera (only `icl`: 640x480, fx 481.2, fy 480, cx 319.5, cy 239.5). "
      "ORB-SLAM3's `Camera1.*` keys are read in place of `Camera.*` when `Camera1.fx` is given (the size from "
      "`Camera1.*` if given, else from `Camera.*`).",
      camera_option_docs()};
  for (const auto& o : dataset_option_table().section().options) camera.options.push_back(o);

  OptionSection enhance = enhance_option_table().section();
  for (const auto& o : track_image_option_table().section().options) enhance.options.push_back(o);

  OptionSection stereo = stereo_option_table().section();
  for (const auto& o : stereo_calibration_option_docs()) stereo.options.push_back(o);

  return {camera, enhance, stereo, tracking_option_table().section(), mapping_option_table().section(),
          pipeline_option_table().section(), synth_option_table().section()};
}

void check_all_settings(const Settings& s) {
  if (has_camera(s)) read_camera(s);
  read_camera_timing(s);
  read_dataset_options(s);
  read_enhance_options(s);
  read_track_image_options(s);
  read_tracking_options(s);
  read_mapping_options(s);
  read_pipeline_options(s);
  read_synth_options(s);
  read_stereo_options(s);
  read_orbslam_stereo_calibration(s);
}

}  // namespace seamesh
