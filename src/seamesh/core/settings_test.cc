#include "seamesh/core/settings.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"
#include "seamesh/core/testing_log.h"

namespace seamesh {
namespace {

// An excerpt of ORB-SLAM2's TUM1.yaml, with its unquoted `key:value` quirk.
const char* kOrbSlam2 = R"(%YAML:1.0
Camera.fx: 517.306408
Camera.fy: 516.469215
Camera.cx: 318.643040
Camera.cy: 255.313989
Camera.k1: 0.262383
Camera.k2: -0.953104
Camera.p1: -0.005358
Camera.p2: 0.002628
Camera.k3: 1.163314
Camera.width: 640
Camera.height: 480
Camera.fps: 30.0
Camera.bf: 40.0
Camera.RGB: 1
ThDepth: 40.0
DepthMapFactor: 5000.0
ORBextractor.nFeatures: 1000
Viewer.PointSize:2
)";

TEST(Settings, ReadsOrbSlam2File) {
  const Settings s = Settings::from_string(kOrbSlam2, "TUM1.yaml");
  const PinholeCamera cam = read_camera(s);
  EXPECT_DOUBLE_EQ(cam.fx(), 517.306408);
  EXPECT_EQ(cam.width(), 640);
  EXPECT_DOUBLE_EQ(cam.distortion()[4], 1.163314);
  EXPECT_EQ(s.get_int("ORBextractor.nFeatures"), 1000);
  EXPECT_TRUE(s.get_bool_or("Camera.RGB", false));
}

TEST(Settings, MissingRequiredKeyNamesKeyAndFile) {
  const Settings s = Settings::from_string("%YAML:1.0\nCamera.fx: 500\n", "my.yaml");
  try {
    s.get_double("Camera.fy");
    FAIL() << "no throw";
  } catch (const SettingsError& e) {
    EXPECT_NE(std::string(e.what()).find("Camera.fy"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("my.yaml"), std::string::npos);
  }
  EXPECT_THROW(read_camera(s), SettingsError);
}

TEST(Settings, WrongTypeAndRangeAreErrors) {
  const Settings s = Settings::from_string("a: hello\nb: 2.5\nc: 7\n", "x.yaml");
  EXPECT_THROW(s.get_double("a"), SettingsError);
  EXPECT_THROW(s.get_int("b"), SettingsError);
  EXPECT_THROW(s.get_int("c", 0, 5), SettingsError);
  EXPECT_EQ(s.get_int("c", 0, 10), 7);
  EXPECT_THROW(s.get_choice_or("a", "x", {"x", "y"}), SettingsError);
}

TEST(Settings, DefaultsAndUnusedKeys) {
  const Settings s = Settings::from_string("Mapping:\n  lp_px: 40\nUnknown.key: 3\n", "x.yaml");
  EXPECT_DOUBLE_EQ(s.get_double_or("Mapping.lp_px", 10), 40);  // nested map flattened
  EXPECT_DOUBLE_EQ(s.get_double_or("Mapping.lv_m", 0.2), 0.2);
  const auto unused = s.unused_keys();
  ASSERT_EQ(unused.size(), 1u);
  EXPECT_EQ(unused[0], "Unknown.key");
}

TEST(Settings, EffectiveSettingsRoundTrip) {
  Settings s = Settings::from_string(kOrbSlam2, "TUM1.yaml");
  s.set("Mapping.window", "25");
  read_camera(s);
  s.get_int_or("Mapping.window", 10);
  s.get_string_or("Enhance.method", "physical");
  const std::string dir = testing::make_temp_dir("settings");
  s.write_effective(dir + "/settings.yaml");
  const Settings back = Settings::load(dir + "/settings.yaml");
  EXPECT_DOUBLE_EQ(back.get_double("Camera.fx"), 517.306408);
  EXPECT_EQ(back.get_int("Mapping.window"), 25);
  EXPECT_EQ(back.get_string("Enhance.method"), "physical");
}

TEST(Settings, NumericLookingStrings) {
  Settings s = Settings::from_string("Synth.water: 5\nEnhance.method: none\n");
  EXPECT_EQ(s.get_string("Synth.water"), "5");
  s.set("Synth.water", "7");
  EXPECT_EQ(s.get_string("Synth.water"), "7");
  EXPECT_EQ(s.get_int("Synth.water"), 7);
  s.set("Demo.type", "1e3");
  EXPECT_EQ(s.get_string("Demo.type"), "1e3");
}

TEST(Settings, Orbslam3CameraNames) {
  const Settings s = Settings::from_string(
      "Camera1.fx: 500\nCamera1.fy: 501\nCamera1.cx: 320\nCamera1.cy: 240\nCamera.width: 640\nCamera.height: 480\n");
  const PinholeCamera cam = read_camera(s);
  EXPECT_DOUBLE_EQ(cam.fy(), 501);
}

TEST(Settings, NegativeFyIsMadeRightHanded) {
  const Settings s = Settings::from_string(
      "Camera.fx: 481.2\nCamera.fy: -480.0\nCamera.cx: 319.5\nCamera.cy: 239.5\nCamera.width: 640\nCamera.height: 480\n");
  const PinholeCamera cam = read_camera(s);
  EXPECT_GT(cam.fy(), 0);
  // Right-handed: a point below the optical axis (y > 0) projects below the centre.
  EXPECT_GT(cam.project(Eigen::Vector3d(0, 0.5, 2)).y(), cam.cy());
  EXPECT_NE(s.effective_yaml().find("Camera.handedness_fixed: 1"), std::string::npos);
}

TEST(Settings, MissingFileIsError) {
  EXPECT_THROW(Settings::load("/nonexistent/settings.yaml"), SettingsError);
  const std::string dir = testing::make_temp_dir("settings_bad");
  std::ofstream(dir + "/bad.yaml") << "%YAML:1.0\na: [1, 2\n";
  EXPECT_THROW(Settings::load(dir + "/bad.yaml"), SettingsError);
}

// An empty file, one with only comments, a folder, or a top level that is not
// a map raised OpenCV's "isMap()" assertion as an unexpected error.
TEST(Settings, EmptyCommentOnlyAndFolderNameTheFile) {
  const std::string dir = testing::make_temp_dir("settings_empty");
  std::ofstream(dir + "/empty.yaml").close();
  std::ofstream(dir + "/comment.yaml") << "# only a comment\n";
  std::ofstream(dir + "/directive.yaml") << "%YAML:1.0\n---\n# nothing else\n";
  std::ofstream(dir + "/list.yaml") << "%YAML:1.0\n- 1\n- 2\n";
  std::filesystem::create_directories(dir + "/folder.yaml");
  for (const char* f : {"empty.yaml", "comment.yaml", "directive.yaml", "list.yaml", "folder.yaml"}) {
    const std::string path = dir + "/" + f;
    try {
      Settings::load(path);
      ADD_FAILURE() << f << " accepted";
    } catch (const SettingsError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find("isMap"), std::string::npos) << e.what();
    }
  }
}

TEST(Settings, DuplicateKeyWarnsNamingKeyAndFile) {
  Settings s;
  const std::string log = testing::captured_log([&] {
    s = Settings::from_string("Camera.fy: 500\nCamera.fx: 1\nCamera.fy: 600\n", "dup.yaml");
  });
  EXPECT_NE(log.find("'Camera.fy'"), std::string::npos) << log;
  EXPECT_NE(log.find("dup.yaml"), std::string::npos) << log;
  EXPECT_EQ(log.find("Camera.fx"), std::string::npos) << log;
  EXPECT_DOUBLE_EQ(s.get_double("Camera.fy"), 500);  // FileStorage's first value, as before
  // A dotted key and its nested spelling are the same key.
  const std::string nested = testing::captured_log([&] {
    s = Settings::from_string("Mapping.lp_px: 40\nMapping:\n  lp_px: 50\n", "nested.yaml");
  });
  EXPECT_NE(nested.find("'Mapping.lp_px'"), std::string::npos) << nested;
  EXPECT_DOUBLE_EQ(s.get_double("Mapping.lp_px"), 40);
  EXPECT_TRUE(testing::captured_log([&] { Settings::from_string(kOrbSlam2, "TUM1.yaml"); }).empty());
}

// Every string value written to settings.yaml reads back as itself: a quote
// or a backslash made the file unreadable.
// OpenCV's YAML parser loops forever on some malformed text (found by
// fuzz_settings); such text is refused first, naming the line.
TEST(Settings, MalformedTextIsRefusedBeforeTheParser) {
  const std::pair<const char*, const char*> bad[] = {
      {" a: 1\ne:--\nd: ]\n", "line 1"},           // the hang fuzz_settings found
      {"A.b: 1\n  C.d: 2\n", "line 2"},             // indented under no block
      {"A.b: [1, 2\nC.d: 3\n", "never closed"},     // flow list open at the end
      {"A.b: 1]\n", "line 1"},                       // closes nothing
      {"A.b: \"open\n", "line 1"},                  // quote not closed
      {"just text\n", "line 1"},                     // no key
      {"A.b: 1\n%YAML:1.0\n", "line 2"},            // a directive after the first line
  };
  for (const auto& [text, where] : bad) {
    try {
      Settings::from_string(text, "bad.yaml");
      ADD_FAILURE() << text;
    } catch (const SettingsError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << text << " -> " << e.what();
    }
  }
  EXPECT_THROW(Settings::from_string(std::string("A.b: 1\n\0", 9), "nul.yaml"), SettingsError);
  // What settings files do hold still reads: a matrix block, a flow list over
  // two lines, comments, quotes with '#', brackets and escapes.
  const Settings s = Settings::from_string(
      "%YAML:1.0\n---\n# comment\nLEFT.K: !!opencv-matrix\n   rows: 1\n   cols: 3\n   dt: d\n"
      "   data: [1.0, 2.0,\n          3.0]\nA.s: \"a # b [c] \\\"q\\\"\"  # trailing\nA.n: 5\n",
      "good.yaml");
  EXPECT_EQ(s.get_int("A.n"), 5);
  EXPECT_EQ(s.get_string("A.s"), "a # b [c] \"q\"");
  // Nested maps, in block and in flow style, and ORB-SLAM2's `KEY:VALUE`.
  const Settings n = Settings::from_string("Mapping:\n  lp_px: 40\n  Sub:\n    deep: 2\nEnhance: {method: none}\nViewer.PointSize:2\n",
                                           "nested.yaml");
  EXPECT_EQ(n.get_int("Mapping.lp_px"), 40);
  EXPECT_EQ(n.get_int("Mapping.Sub.deep"), 2);
  EXPECT_EQ(n.get_string("Enhance.method"), "none");
  EXPECT_EQ(n.get_int("Viewer.PointSize"), 2);
}

TEST(Settings, EffectiveStringsRoundTrip) {
  const std::vector<std::string> values = {"say \"hi\"", "C:\\dir\\", "a\tb", "two\nlines", "caf\xc3\xa9",
                                           "# not a comment", "key: value", "  spaced  ", "", "'single'",
                                           "\"", "\\", "\\\"", "50%"};
  Settings s = Settings::from_string("Other.name: \"x\\\"y\"\n", "name\nwith newline.yaml");
  for (size_t i = 0; i < values.size(); ++i) {
    s.set("Test.v" + std::to_string(i), values[i]);
    s.get_string("Test.v" + std::to_string(i));
  }
  s.get_string_or("Test.default", "default with \"quotes\" and \\");
  EXPECT_EQ(s.get_string("Other.name"), "x\"y");
  const std::string dir = testing::make_temp_dir("settings_quote");
  s.write_effective(dir + "/settings.yaml");
  const Settings back = Settings::load(dir + "/settings.yaml");
  for (size_t i = 0; i < values.size(); ++i)
    EXPECT_EQ(back.get_string("Test.v" + std::to_string(i)), values[i]) << i;
  EXPECT_EQ(back.get_string("Test.default"), "default with \"quotes\" and \\");
  EXPECT_EQ(back.get_string("Other.name"), "x\"y");
  // A control character cannot be written back; it is refused by name.
  s.set("Test.bell", std::string("a\x07" "b"));
  try {
    s.get_string("Test.bell");
    FAIL();
  } catch (const SettingsError& e) {
    EXPECT_NE(std::string(e.what()).find("Test.bell"), std::string::npos);
  }
}

}  // namespace
}  // namespace seamesh

namespace seamesh {
namespace {

TEST(Error, FailedInternalCheckIsNotABadInputError) {
  // Handlers of bad input catch Error (a skipped frame, a refused file); a
  // failed internal check must pass through them to the CLI's bug report.
  bool caught_as_error = false, caught_as_internal = false;
  try {
    SEAMESH_CHECK(1 + 1 == 3, "arithmetic");
  } catch (const Error&) {
    caught_as_error = true;
  } catch (const InternalError& e) {
    caught_as_internal = true;
    EXPECT_NE(std::string(e.what()).find("internal check failed: 1 + 1 == 3 (arithmetic)"), std::string::npos);
  }
  EXPECT_FALSE(caught_as_error);
  EXPECT_TRUE(caught_as_internal);
  EXPECT_NO_THROW(SEAMESH_CHECK(true, "never"));
}

}  // namespace
}  // namespace seamesh

namespace seamesh {
namespace {

TEST(Settings, MatricesReadByShapeAndRoundTrip) {
  const Settings s = Settings::from_string(
      "LEFT.K: !!opencv-matrix\n   rows: 2\n   cols: 2\n   dt: d\n   data:[1.5, 0, 0,\n          2]\nA.n: 1\n", "m.yaml");
  EXPECT_EQ(s.get_matrix("LEFT.K", 2, 2), (std::vector<double>{1.5, 0, 0, 2}));
  EXPECT_EQ(s.get_matrix("LEFT.K", 0, 0).size(), 4u);
  EXPECT_THROW(s.get_matrix("LEFT.K", 3, 3), SettingsError);  // wrong shape
  EXPECT_THROW(s.get_matrix("A.n", 1, 1), SettingsError);     // not a matrix
  EXPECT_THROW(s.get_matrix("LEFT.R", 3, 3), SettingsError);  // missing
  EXPECT_THROW(s.get_int("LEFT.K.rows"), SettingsError);      // one key, not flattened
  // The effective settings hold it, and read back to the same matrix.
  const Settings back = Settings::from_string(s.effective_yaml(), "effective.yaml");
  EXPECT_EQ(back.get_matrix("LEFT.K", 2, 2), (std::vector<double>{1.5, 0, 0, 2}));
}

}  // namespace
}  // namespace seamesh
