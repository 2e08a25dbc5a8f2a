#include "seamesh/water/degrade.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"
#include "seamesh/water/depth_fill.h"
#include "seamesh/water/water_model.h"

namespace seamesh {
namespace {

cv::Mat texture(int w, int h, uint64_t seed) {
  cv::Mat img(h, w, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(img, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.0);
  return img;
}

WaterParams quiet(const std::string& type) {
  WaterParams p = water_preset(type);
  p.shot_dn2_per_dn = 0;
  p.read_sigma_dn = 0;
  return p;
}

double max_abs_diff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  double m;
  cv::minMaxLoc(d.reshape(1), nullptr, &m);
  return m;
}

TEST(WaterModel, PresetsFollowTheTable) {
  WaterParams p = water_preset("7");
  EXPECT_NEAR(p.beta[0], -std::log(0.62), 1e-12);
  EXPECT_NEAR(p.beta[2], -std::log(0.50), 1e-12);
  for (const auto& t : jerlov_types()) EXPECT_NO_THROW(water_preset(t).check()) << t;
  try {
    water_preset("12");
    FAIL() << "no throw";
  } catch (const Error& e) {
    std::string m = e.what();
    EXPECT_NE(m.find("'12'"), std::string::npos);
    EXPECT_NE(m.find("IA"), std::string::npos);  // lists the valid types
  }
}

TEST(WaterModel, YamlRecordsEveryParameter) {
  WaterParams p = water_preset("5");
  p.range_scale = 2.5;
  const std::string dir = testing::make_temp_dir("water_yaml");
  write_water_yaml(dir + "/water.yaml", p, {"seed: 7"});
  cv::FileStorage fs(dir + "/water.yaml", cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  EXPECT_DOUBLE_EQ(static_cast<double>(fs["Water.range_scale"]), 2.5);
  EXPECT_NEAR(static_cast<double>(fs["Water.beta_per_m"][0]), p.beta[0], 1e-8);
  EXPECT_EQ(static_cast<int>(fs["seed"]), 7);
}

TEST(Degrade, ZeroRangeGivesTheCleanImage) {
  cv::Mat img = texture(64, 48, 1);
  cv::Mat depth(img.size(), CV_32F, cv::Scalar(1e-7f));
  EXPECT_LE(max_abs_diff(degrade_image(img, depth, quiet("9"), 0), img), 1.0);
}

TEST(Degrade, LargeRangeTendsToVeilingLight) {
  cv::Mat img = texture(64, 48, 2);
  cv::Mat depth(img.size(), CV_32F, cv::Scalar(500.f));
  WaterParams p = quiet("5");
  cv::Mat out = degrade_image(img, depth, p, 0);
  cv::Mat binf(img.size(), CV_8UC3,
               cv::Scalar(p.B_inf[2] * 255 + 0.5, p.B_inf[1] * 255 + 0.5, p.B_inf[0] * 255 + 0.5));
  EXPECT_LE(max_abs_diff(out, binf), 1.0);
}

TEST(Degrade, MonotonicInBeta) {
  cv::Mat img = texture(64, 48, 3);
  cv::Mat depth(img.size(), CV_32F, cv::Scalar(3.f));
  WaterParams p = quiet("3");
  p.psf_sigma_px_per_m = 0;  // isolate attenuation
  double prev = 1e9;
  for (double s : {0.5, 1.0, 2.0, 4.0}) {
    WaterParams q = p;
    for (auto& b : q.beta) b *= s;
    cv::Mat out = degrade_image(img, depth, q, 0);
    // Distance to the veiling light shrinks as the water gets murkier.
    cv::Mat binf(img.size(), CV_8UC3,
                 cv::Scalar(q.B_inf[2] * 255, q.B_inf[1] * 255, q.B_inf[0] * 255));
    double d = cv::norm(out, binf, cv::NORM_L1);
    EXPECT_LT(d, prev) << "beta scale " << s;
    prev = d;
  }
}

TEST(Degrade, DeterministicUnderSeed) {
  cv::Mat img = texture(80, 60, 4);
  cv::Mat depth(img.size(), CV_32F, cv::Scalar(2.f));
  WaterParams p = water_preset("5");
  cv::Mat a = degrade_image(img, depth, p, 42), b = degrade_image(img, depth, p, 42),
          c = degrade_image(img, depth, p, 43);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 0.0);
}

TEST(Degrade, InvalidDepthIsFilledFromNeighbours) {
  cv::Mat img = texture(64, 48, 5);
  cv::Mat full(img.size(), CV_32F, cv::Scalar(2.f));
  cv::Mat holes = full.clone();
  holes(cv::Rect(10, 10, 6, 6)).setTo(std::numeric_limits<float>::quiet_NaN());
  holes(cv::Rect(40, 20, 5, 5)).setTo(0.f);
  WaterParams p = quiet("7");
  EXPECT_LE(max_abs_diff(degrade_image(img, holes, p, 0), degrade_image(img, full, p, 0)), 1.0);
  // Everything invalid: the fallback depth.
  cv::Mat none(img.size(), CV_32F, cv::Scalar(0.f));
  cv::Mat fb(img.size(), CV_32F, cv::Scalar(static_cast<float>(p.fallback_depth_m)));
  EXPECT_LE(max_abs_diff(degrade_image(img, none, p, 0), degrade_image(img, fb, p, 0)), 1.0);
  // The fill interpolates between different neighbours.
  cv::Mat ramp(1, 9, CV_32F);
  for (int i = 0; i < 9; ++i) ramp.at<float>(0, i) = i < 3 ? 1.f : i > 5 ? 3.f : 0.f;
  cv::Mat f = fill_invalid_depth(ramp, 9.f);
  for (int i = 3; i <= 5; ++i) {
    EXPECT_GE(f.at<float>(0, i), 1.f);
    EXPECT_LE(f.at<float>(0, i), 3.f);
  }
}

TEST(Degrade, RejectsMismatchedInput) {
  cv::Mat img = texture(64, 48, 6);
  cv::Mat depth(10, 10, CV_32F, cv::Scalar(1.f));
  EXPECT_THROW(degrade_image(img, depth, water_preset("1"), 0), Error);
  WaterParams p = water_preset("1");
  p.range_scale = -1;
  EXPECT_THROW(degrade_image(img, cv::Mat(img.size(), CV_32F, cv::Scalar(1.f)), p, 0), Error);
}

TEST(Degrade, LightDimsFarSurfaces) {
  cv::Mat img(48, 64, CV_8UC3, cv::Scalar(200, 200, 200));
  WaterParams p = quiet("1");
  p.light.enabled = true;
  p.light.offset_m = {0, 0, 0};
  p.psf_sigma_px_per_m = 0;
  for (auto& b : p.B_inf) b = 0;  // only the lit direct signal
  cv::Mat near(img.size(), CV_32F, cv::Scalar(1.f)), far(img.size(), CV_32F, cv::Scalar(4.f));
  cv::Scalar mn = cv::mean(degrade_image(img, near, p, 0)), mf = cv::mean(degrade_image(img, far, p, 0));
  EXPECT_GT(mn[1], 2 * mf[1]);  // inverse square plus the extra path
}

}  // namespace
}  // namespace seamesh
