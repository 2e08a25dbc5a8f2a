#include "seamesh/water/track_image.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

// A hazy frame: a ramp of texture squeezed into [lo, lo + span] grey levels.
cv::Mat hazy(int lo, int span, int seed) {
  cv::Mat g(120, 160, CV_8U);
  cv::RNG rng(seed);
  for (int y = 0; y < g.rows; ++y)
    for (int x = 0; x < g.cols; ++x) g.at<uchar>(y, x) = static_cast<uchar>(lo + (((x / 8 + y / 8) % 2) ? span : 0) * (x % 17) / 16);
  cv::Mat bgr;
  cv::cvtColor(g, bgr, cv::COLOR_GRAY2BGR);
  return bgr;
}

TrackImageOptions luma_options() {
  TrackImageOptions o;
  o.mode = "luma";
  return o;
}

TEST(TrackImage, LumaStretchesALowContrastFrameMonotonically) {
  TrackImageMaker m(luma_options(), "physical");
  const cv::Mat in = hazy(100, 40, 1);
  const cv::Mat out = m.make(in, cv::Mat());
  ASSERT_EQ(out.type(), CV_8UC1);
  ASSERT_EQ(out.size(), in.size());
  double lo, hi;
  cv::minMaxLoc(out, &lo, &hi);
  EXPECT_GT(hi - lo, 120.0);  // 40 levels stretched by the capped gain of 4
  EXPECT_NEAR(m.gain(), 4.0, 1e-9);
  // Monotone: the order of any two pixels is kept.
  cv::Mat g;
  cv::cvtColor(in, g, cv::COLOR_BGR2GRAY);
  for (int x = 1; x < g.cols; ++x) {
    const int a = g.at<uchar>(5, x - 1), b = g.at<uchar>(5, x);
    const int oa = out.at<uchar>(5, x - 1), ob = out.at<uchar>(5, x);
    if (a < b) {
      EXPECT_LE(oa, ob);
    } else if (a > b) {
      EXPECT_GE(oa, ob);
    }
  }
}

TEST(TrackImage, FullRangeFrameKeepsUnitGain) {
  TrackImageMaker m(luma_options(), "physical");
  cv::Mat in(64, 64, CV_8UC3);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) in.at<cv::Vec3b>(y, x) = cv::Vec3b::all(static_cast<uchar>((x * 4 + y) % 256));
  m.make(in, cv::Mat());
  EXPECT_NEAR(m.gain(), 1.0, 1e-9);
}

TEST(TrackImage, MapMovesSlowlyBetweenEstimates) {
  TrackImageOptions o = luma_options();
  o.every = 1;
  o.smoothing = 0.2;
  TrackImageMaker m(o, "physical");
  m.make(hazy(100, 40, 1), cv::Mat());
  const double g0 = m.gain();
  // A frame with four times the contrast: the gain moves a fifth of the way (in log).
  m.make(hazy(40, 160, 2), cv::Mat());
  const double g1 = m.gain();
  EXPECT_LT(g1, g0);
  EXPECT_GT(g1, 0.7 * g0);
}

TEST(TrackImage, RawAndEnhancedModes) {
  const cv::Mat raw = hazy(100, 40, 1);
  cv::Mat enh = raw.clone();
  enh.setTo(cv::Scalar(10, 20, 30));
  TrackImageOptions o;
  o.mode = "raw";
  cv::Mat g;
  cv::cvtColor(raw, g, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::norm(TrackImageMaker(o, "physical").make(raw, enh), g, cv::NORM_INF), 0.0);
  o.mode = "enhanced";
  cv::Mat ge;
  cv::cvtColor(enh, ge, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::norm(TrackImageMaker(o, "physical").make(raw, enh), ge, cv::NORM_INF), 0.0);
  EXPECT_THROW(TrackImageMaker(o, "physical").make(raw, cv::Mat()), Error);
  // The enhancer's own tracker image, where it makes one, is what the tracker gets.
  const cv::Mat own(raw.size(), CV_8UC1, cv::Scalar(77));
  EXPECT_EQ(cv::norm(TrackImageMaker(o, "physical").make(raw, enh, own), own, cv::NORM_INF), 0.0);
  EXPECT_THROW(TrackImageMaker(o, "physical").make(raw, enh, own(cv::Rect(0, 0, 8, 8))), Error);
  o.mode = "raw";
  EXPECT_EQ(cv::norm(TrackImageMaker(o, "physical").make(raw, enh, own), g, cv::NORM_INF), 0.0);
}

TEST(TrackImage, SettingsNameTheKey) {
  Settings s = Settings::from_string("%YAML:1.0\nEnhance.track_image: \"sharp\"\n", "t.yaml");
  try {
    read_track_image_options(s);
    FAIL() << "an unknown mode was accepted";
  } catch (const SettingsError& e) {
    EXPECT_NE(std::string(e.what()).find("Enhance.track_image"), std::string::npos) << e.what();
  }
  Settings s2 = Settings::from_string("%YAML:1.0\nEnhance.track_max_gain: 0.5\n", "t.yaml");
  EXPECT_THROW(read_track_image_options(s2), SettingsError);
  EXPECT_EQ(read_track_image_options(Settings()).mode, "auto");
  EXPECT_EQ(TrackImageMaker(TrackImageOptions{}, "physical").mode(), "enhanced");
  EXPECT_EQ(TrackImageMaker(TrackImageOptions{}, "none").mode(), "raw");
}

}  // namespace
}  // namespace seamesh
