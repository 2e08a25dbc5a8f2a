#include "seamesh/pipeline/settings_reference.h"

#include <gtest/gtest.h>

#include <set>

#include "seamesh/core/error.h"
#include "seamesh/mapping/mapping_options.h"
#include "seamesh/tracking/tracker.h"

namespace seamesh {
namespace {

// The effective settings without the header lines (which name the source).
std::string values_of(const Settings& s) {
  std::string out;
  const std::string y = s.effective_yaml();
  size_t pos = 0;
  while (pos < y.size()) {
    size_t end = y.find('\n', pos);
    if (end == std::string::npos) end = y.size();
    const std::string line = y.substr(pos, end - pos);
    if (!line.empty() && line[0] != '#' && line[0] != '%' && line != "---") out += line + "\n";
    pos = end + 1;
  }
  return out;
}

TEST(SettingsReference, EveryKeyOnceAndDocumented) {
  std::set<std::string> keys;
  for (const auto& sec : settings_reference()) {
    EXPECT_FALSE(sec.title.empty());
    for (const auto& o : sec.options) {
      EXPECT_TRUE(keys.insert(o.key).second) << o.key << " is declared twice";
      EXPECT_FALSE(o.doc.empty()) << o.key;
      EXPECT_FALSE(o.unit.empty()) << o.key;
      EXPECT_FALSE(o.range.empty()) << o.key;
      for (const auto& old : o.deprecated_keys) EXPECT_TRUE(keys.insert(old).second) << old;
    }
  }
  EXPECT_GT(keys.size(), 100u);
}

TEST(SettingsReference, PrintedDefaultsAreTheCodesDefaults) {
  // Reading nothing and reading the printed defaults give the same values.
  const Settings none = Settings::from_string("Unrelated.key: 1\n");
  check_all_settings(none);
  const Settings printed = Settings::from_string(options_yaml(settings_reference()), "defaults.yaml");
  check_all_settings(printed);
  EXPECT_EQ(values_of(none), values_of(printed));
  EXPECT_FALSE(values_of(none).empty());
}

TEST(SettingsReference, CheckNamesTheBadKey) {
  for (const char* bad : {"Tracking.min_inliers: 2\n", "Enhance.denoise: 3\n", "Pipeline.drop_every: 1\n",
                          "Mapping.gftt_block_size: 4\n", "Dataset.format: zip\n", "Camera.fps: -1\n"}) {
    const std::string key = std::string(bad).substr(0, std::string(bad).find(':'));
    try {
      check_all_settings(Settings::from_string(bad, "bad.yaml"));
      ADD_FAILURE() << bad << " was accepted";
    } catch (const SettingsError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

TEST(SettingsReference, DeprecatedTrackingKeysStillRead) {
  const Settings s = Settings::from_string("Tracking.ba_keyframes: 7\nTracking.kf_cull_ratio: 0.8\n");
  const TrackingOptions o = read_tracking_options(s);
  EXPECT_EQ(o.local_mapping.ba.max_local_keyframes, 7);
  EXPECT_DOUBLE_EQ(o.local_mapping.cull_ratio, 0.8);
  EXPECT_NE(values_of(s).find("Tracking.ba_max_local_keyframes: 7"), std::string::npos);
  EXPECT_TRUE(s.unused_keys().empty());
}

TEST(SettingsReference, KnownKeysAndTypos) {
  EXPECT_TRUE(is_known_key("Mapping.lp_px"));
  EXPECT_TRUE(is_known_key("Tracking.kf_cull_ratio"));  // deprecated, still read
  EXPECT_TRUE(is_known_key("Camera1.fx"));              // ORB-SLAM3's camera
  EXPECT_TRUE(is_known_key("Viewer.PointSize"));        // ORB-SLAM's, ignored
  EXPECT_FALSE(is_known_key("Mapping.lpx"));
  EXPECT_FALSE(is_known_key("Camera1.nonsense"));
  EXPECT_EQ(closest_key("Mapping.lpx"), "Mapping.lp_px");
  EXPECT_EQ(closest_key("Tracking.min_inlier"), "Tracking.min_inliers");
  EXPECT_EQ(closest_key("Completely.Different.Thing"), "");
}

TEST(SettingsReference, SetOverrideRefusesUnknownKeys) {
  Settings s;
  apply_set_override(s, "Mapping.lp_px=40");
  EXPECT_DOUBLE_EQ(read_mapping_options(s).lp_px, 40);
  try {
    apply_set_override(s, "Mapping.lpx=40");
    FAIL() << "an unknown key was accepted";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("--set"), std::string::npos) << m;
    EXPECT_NE(m.find("did you mean 'Mapping.lp_px'"), std::string::npos) << m;
  }
  EXPECT_THROW(apply_set_override(s, "=3"), Error);
  EXPECT_THROW(apply_set_override(s, "Mapping.lp_px"), Error);
}

}  // namespace
}  // namespace seamesh
