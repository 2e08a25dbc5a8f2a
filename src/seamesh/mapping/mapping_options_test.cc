#include "seamesh/mapping/mapping_options.h"

#include <gtest/gtest.h>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

TEST(MappingOptions, DefaultsPassCheckAndKeysAreRead) {
  EXPECT_NO_THROW(MappingOptions().check());
  const Settings s = Settings::from_string("%YAML:1.0\nMapping.lp_px: 45\nMapping.window_frames: 10\n"
                                           "Mapping.texture_source: \"both\"\n");
  const MappingOptions o = read_mapping_options(s);
  EXPECT_DOUBLE_EQ(o.lp_px, 45);
  EXPECT_EQ(o.window_frames, 10);
  EXPECT_TRUE(o.texture_enhanced());
  EXPECT_TRUE(o.texture_raw());
  EXPECT_DOUBLE_EQ(o.lv_m, MappingOptions().lv_m);
  const MappingOptions r = read_mapping_options(Settings::from_string(
      "%YAML:1.0\nCamera.rolling_shutter_line_s: 3.0e-5\nMapping.rolling_shutter: 1\nMapping.fuse_observations: 8\n"));
  EXPECT_DOUBLE_EQ(r.rolling_shutter_line_s, 3e-5);
  EXPECT_EQ(r.fuse_observations, 8);
  EXPECT_EQ(MappingOptions().rolling_shutter_line_s, 0.0);  // a sensor property: off unless set
  // The camera's one key; the mapper models it only when asked to.
  const MappingOptions off =
      read_mapping_options(Settings::from_string("%YAML:1.0\nCamera.rolling_shutter_line_s: 3.0e-5\n"));
  EXPECT_EQ(off.rolling_shutter_line_s, 0.0);
  // The old mapping key is the camera's, deprecated.
  const MappingOptions old = read_mapping_options(
      Settings::from_string("%YAML:1.0\nMapping.rolling_shutter_line_s: 2.0e-5\nMapping.rolling_shutter: 1\n"));
  EXPECT_DOUBLE_EQ(old.rolling_shutter_line_s, 2e-5);
}

TEST(MappingOptions, BadValuesNameTheKey) {
  try {
    read_mapping_options(Settings::from_string("%YAML:1.0\nMapping.grazing_d: 1.5\n", "test.yaml"));
    FAIL() << "no error";
  } catch (const SettingsError& e) {
    EXPECT_NE(std::string(e.what()).find("Mapping.grazing_d"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_mapping_options(Settings::from_string("%YAML:1.0\nMapping.texture_source: \"sepia\"\n")),
               SettingsError);
  for (const char* bad : {"Camera.rolling_shutter_line_s: 0.01\n", "Mapping.fuse_observations: 0\n"}) {
    try {
      read_mapping_options(Settings::from_string(std::string("%YAML:1.0\n") + bad, "test.yaml"));
      ADD_FAILURE() << bad << " was accepted";
    } catch (const SettingsError& e) {
      const std::string key = std::string(bad).substr(0, std::string(bad).find(':'));
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
  MappingOptions o;
  o.atlas_page_px = 64;  // cannot hold a 60 px triangle's patch with margins
  EXPECT_THROW(o.check(), SettingsError);
}

}  // namespace
}  // namespace seamesh
