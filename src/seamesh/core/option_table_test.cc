#include "seamesh/core/option_table.h"

#include <gtest/gtest.h>

namespace seamesh {
namespace {

struct Inner {
  int iterations = 4;
};
struct Demo {
  double gain = 0.5;
  int frames = 25;
  bool fill = false;
  std::string mode = "fast";
  std::string path;
  Inner ba;
  double lo = 1, hi = 2;
};

OptionTable<Demo> demo_table() {
  OptionTable<Demo> t("Demo", "Read by tests.");
  t.real("Demo.gain", &Demo::gain, OptionRange::left_open(0, 1), "-", "Gain.");
  t.integer("Demo.frames", &Demo::frames, OptionRange::closed(1, 1000), "frames", "Window.");
  t.flag("Demo.fill", &Demo::fill, "Fill gaps.");
  t.choice("Demo.mode", &Demo::mode, {"fast", "slow"}, "Mode.");
  t.text("Demo.path", &Demo::path, "path", "A file.");
  t.integer("Demo.ba_iterations", field(&Demo::ba, &Inner::iterations), OptionRange::at_least(0), "iterations", "BA.")
      .deprecated("Demo.old_iterations");
  t.real("Demo.lo", &Demo::lo, OptionRange::any(), "m", "Low.");
  t.real("Demo.hi", &Demo::hi, OptionRange::any(), "m", "High.").rule("above Demo.lo");
  t.cross_check([](const Demo& d) {
    if (!(d.hi > d.lo)) throw SettingsError("key 'Demo.hi' must be above Demo.lo");
  });
  return t;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const SettingsError& e) {
    return e.what();
  }
  return "";
}

TEST(OptionRange, ContainsRespectsOpenEnds) {
  EXPECT_TRUE(OptionRange::closed(0, 1).contains(0));
  EXPECT_TRUE(OptionRange::closed(0, 1).contains(1));
  EXPECT_FALSE(OptionRange::left_open(0, 1).contains(0));
  EXPECT_TRUE(OptionRange::left_open(0, 1).contains(1));
  EXPECT_FALSE(OptionRange::right_open(0, 1).contains(1));
  EXPECT_FALSE(OptionRange::above(0).contains(0));
  EXPECT_TRUE(OptionRange::above(0).contains(1e300));
  EXPECT_FALSE(OptionRange::any().contains(std::nan("")));
  EXPECT_FALSE(OptionRange::any().contains(Settings::kInf));
}

TEST(OptionRange, TextNamesTheInterval) {
  EXPECT_EQ(OptionRange::left_open(0, 4).text(), "in (0, 4]");
  EXPECT_EQ(OptionRange::closed(-0.001, 0.001).text(), "in [-0.001, 0.001]");
  EXPECT_EQ(OptionRange::at_least(0).text(), "at least 0");
  EXPECT_EQ(OptionRange::above(1.5).text(), "above 1.5");
  EXPECT_EQ(OptionRange::any().text(), "any");
}

TEST(OptionTable, ReadsGivenValuesAndKeepsDefaults) {
  const auto t = demo_table();
  const Settings s = Settings::from_string("Demo.gain: 0.25\nDemo: {mode: slow, ba_iterations: 7}\n", "demo.yaml");
  const Demo d = t.read(s);
  EXPECT_DOUBLE_EQ(d.gain, 0.25);
  EXPECT_EQ(d.mode, "slow");
  EXPECT_EQ(d.ba.iterations, 7);
  EXPECT_EQ(d.frames, 25);
  EXPECT_FALSE(d.fill);
  // Every value read or defaulted is in the effective settings.
  const std::string eff = s.effective_yaml();
  EXPECT_NE(eff.find("Demo.frames: 25"), std::string::npos) << eff;
  EXPECT_NE(eff.find("Demo.gain: 0.25"), std::string::npos) << eff;
}

TEST(OptionTable, OutOfRangeNamesKeyFileAndRange) {
  const auto t = demo_table();
  const std::string e = error_of([&] { t.read(Settings::from_string("Demo.gain: 0\n", "demo.yaml")); });
  EXPECT_NE(e.find("demo.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("Demo.gain"), std::string::npos) << e;
  EXPECT_NE(e.find("in (0, 1]"), std::string::npos) << e;
  EXPECT_NE(error_of([&] { t.read(Settings::from_string("Demo.frames: 2.5\n")); }).find("integer"), std::string::npos);
  EXPECT_NE(error_of([&] { t.read(Settings::from_string("Demo.mode: medium\n")); }).find("fast, slow"),
            std::string::npos);
}

TEST(OptionTable, CheckFindsTheBadFieldOfAStruct) {
  const auto t = demo_table();
  Demo d;
  EXPECT_NO_THROW(t.check(d));
  d.ba.iterations = -1;
  EXPECT_NE(error_of([&] { t.check(d); }).find("Demo.ba_iterations"), std::string::npos);
  d = Demo{};
  d.hi = 0;
  EXPECT_NE(error_of([&] { t.check(d); }).find("above Demo.lo"), std::string::npos);
  const std::string e = error_of([&] { t.read(Settings::from_string("Demo.hi: 0.5\n", "x.yaml")); });
  EXPECT_NE(e.find("x.yaml"), std::string::npos) << e;
}

TEST(OptionTable, DeprecatedKeyIsReadUnderItsNewName) {
  const auto t = demo_table();
  const Settings s = Settings::from_string("Demo.old_iterations: 9\n");
  EXPECT_EQ(t.read(s).ba.iterations, 9);
  const std::string eff = s.effective_yaml();
  EXPECT_NE(eff.find("Demo.ba_iterations: 9"), std::string::npos) << eff;
  EXPECT_EQ(eff.find("Demo.old_iterations"), std::string::npos) << eff;
  EXPECT_TRUE(s.unused_keys().empty());
  // The new key wins when both are given.
  EXPECT_EQ(t.read(Settings::from_string("Demo.old_iterations: 9\nDemo.ba_iterations: 3\n")).ba.iterations, 3);
}

TEST(OptionTable, RequiredKeyMustBeGiven) {
  OptionTable<Demo> t("Demo", "");
  t.real("Demo.gain", &Demo::gain, OptionRange::any(), "-", "Gain.").required();
  EXPECT_NE(error_of([&] { t.read(Settings::from_string("Other: 1\n")); }).find("required"), std::string::npos);
  EXPECT_DOUBLE_EQ(t.read(Settings::from_string("Demo.gain: 3\n")).gain, 3);
  EXPECT_TRUE(t.section().options[0].required());
}

TEST(OptionTable, KeyMapReadsAliasedKeys) {
  const auto t = demo_table();
  const Settings s = Settings::from_string("Alt.gain: 0.75\n");
  const Demo d = t.read(s, Demo{}, [](const std::string& k) { return k == "Demo.gain" ? "Alt.gain" : k; });
  EXPECT_DOUBLE_EQ(d.gain, 0.75);
}

TEST(OptionTable, DocsCarryDefaultsRangesAndDeprecations) {
  const OptionSection sec = demo_table().section();
  ASSERT_EQ(sec.options.size(), 8u);
  EXPECT_EQ(sec.options[0].default_yaml, "0.5");
  EXPECT_EQ(sec.options[2].default_yaml, "false");
  EXPECT_EQ(sec.options[3].default_yaml, "\"fast\"");
  EXPECT_EQ(sec.options[3].range, "one of: fast, slow");
  EXPECT_EQ(sec.options[7].range, "above Demo.lo");
  const std::string md = options_markdown({sec});
  EXPECT_NE(md.find("| `Demo.frames` | `25` | frames | in [1, 1000] | Window. |"), std::string::npos) << md;
  EXPECT_NE(md.find("Formerly `Demo.old_iterations`"), std::string::npos) << md;
}

TEST(OptionTable, DefaultsYamlReadsBackToTheDefaults) {
  OptionTable<Demo> t = demo_table();
  const std::string yaml = options_yaml({t.section()});
  const Settings s = Settings::from_string(yaml, "defaults.yaml");
  const Demo d = t.read(s);
  EXPECT_DOUBLE_EQ(d.gain, Demo{}.gain);
  EXPECT_EQ(d.mode, Demo{}.mode);
  EXPECT_EQ(d.path, Demo{}.path);
  EXPECT_TRUE(s.unused_keys().empty());
  for (const auto& o : t.section().options) EXPECT_TRUE(s.has(o.key)) << o.key;
}

}  // namespace
}  // namespace seamesh
