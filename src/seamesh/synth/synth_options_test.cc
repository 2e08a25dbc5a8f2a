#include "seamesh/synth/synth_options.h"

#include <gtest/gtest.h>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

TEST(SynthOptions, DefaultsAreValid) {
  SynthOptions o;
  EXPECT_NO_THROW(o.check());
  EXPECT_DOUBLE_EQ(o.cx_px(), 319.5);
  EXPECT_DOUBLE_EQ(o.cy_px(), 239.5);
  EXPECT_DOUBLE_EQ(o.duration_s(), 10.0);
  EXPECT_EQ(o.camera().width(), 640);
  EXPECT_FALSE(o.camera().has_distortion());
}

TEST(SynthOptions, ReadsSynthKeys) {
  const Settings s = Settings::from_string(R"(%YAML:1.0
Synth.frames: 90
Synth.path: lawnmower
Synth.altitude_m: 3.5
Synth.seed: 42
Synth.cx: 300.0
)",
                                           "synth.yaml");
  const SynthOptions o = read_synth_options(s);
  EXPECT_EQ(o.frames, 90);
  EXPECT_EQ(o.path, "lawnmower");
  EXPECT_DOUBLE_EQ(o.altitude_m, 3.5);
  EXPECT_EQ(o.seed, 42u);
  EXPECT_DOUBLE_EQ(o.cx_px(), 300.0);
  EXPECT_DOUBLE_EQ(o.speed_mps, 0.5);  // defaulted
  EXPECT_EQ(o.seabed, "natural");      // defaulted
}

TEST(SynthOptions, UniformSeabedAndItsTile) {
  const SynthOptions o =
      read_synth_options(Settings::from_string("%YAML:1.0\nSynth.seabed: uniform\nSynth.seabed_tile_m: 0.5\n"));
  EXPECT_EQ(o.seabed, "uniform");
  EXPECT_DOUBLE_EQ(o.seabed_tile_m, 0.5);
}

#ifdef SEAMESH_HAVE_WATER
TEST(SynthOptions, NumericWaterTypeReadsAsItsName) {
  EXPECT_EQ(read_synth_options(Settings::from_string("%YAML:1.0\nSynth.water: 5\n")).water, "5");
  EXPECT_EQ(read_synth_options(Settings::from_string("%YAML:1.0\nSynth.water: IB\n")).water, "IB");
  Settings s;
  s.set("Synth.water", std::string("3"));
  EXPECT_EQ(read_synth_options(s).water, "3");
}
#endif

TEST(SynthOptions, BadValuesNameTheKey) {
  auto expect_key = [](const std::string& yaml, const std::string& key) {
    try {
      read_synth_options(Settings::from_string("%YAML:1.0\n" + yaml, "bad.yaml"));
      ADD_FAILURE() << "no error for " << yaml;
    } catch (const SettingsError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  expect_key("Synth.frames: 0\n", "Synth.frames");
  expect_key("Synth.path: spiral\n", "Synth.path");
  expect_key("Synth.seabed: checkerboard\n", "Synth.seabed");
  expect_key("Synth.seabed_tile_m: 0.01\n", "Synth.seabed_tile_m");
  expect_key("Synth.pitch_deg: 5\n", "Synth.pitch_deg");
  expect_key("Synth.water: muddy\n", "Synth.water");
  expect_key("Synth.max_depth_m: 20\n", "Synth.max_depth_m");
  SynthOptions o;
  o.heave_m = 2.0;  // more than half the altitude
  EXPECT_THROW(o.check(), SettingsError);
}

}  // namespace
}  // namespace seamesh
