#include "seamesh/water/track_snr.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"
#include "seamesh/core/settings.h"
#include "seamesh/water/enhancer.h"
#include "seamesh/water/physical_enhancer.h"

namespace seamesh {
namespace {

constexpr double kBeta = 0.5, kBinf = 0.3, kNearM = 1.0, kFarM = 4.0;

// Sensor noise of the frames: var = 0.05 I + 0.64 (DN^2).
uchar noisy(double I, std::mt19937& rng) {
  std::normal_distribution<double> n01(0.0, 1.0);
  return cv::saturate_cast<uchar>(std::lround(I + std::sqrt(0.05 * I + 0.64) * n01(rng)));
}

// A grey checker of 16 px squares: sharp in the near (left) half at 1 m,
// blurred (Gaussian, sigma 3 px) in the far (right) half at 4 m, seen
// through water of beta 0.5 / m with noise. Depth in metres.
struct HalfFrame {
  cv::Mat bgr, depth;
  WaterEstimate water;
};
HalfFrame sharp_near_blurred_far(int W, int H, unsigned seed) {
  cv::Mat J(H, W, CV_32F);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) J.at<float>(y, x) = ((x / 16 + y / 16) % 2) ? 0.9f : 0.1f;
  cv::Mat blurred;
  cv::GaussianBlur(J, blurred, {0, 0}, 3.0);
  blurred(cv::Rect(W / 2, 0, W - W / 2, H)).copyTo(J(cv::Rect(W / 2, 0, W - W / 2, H)));
  HalfFrame f{cv::Mat(H, W, CV_8UC3), cv::Mat(H, W, CV_32F), {}};
  std::mt19937 rng(seed);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double z = x < W / 2 ? kNearM : kFarM, t = std::exp(-kBeta * z);
      f.depth.at<float>(y, x) = static_cast<float>(z);
      const double I = 255.0 * (J.at<float>(y, x) * t + kBinf * (1 - t));
      for (int c = 0; c < 3; ++c) f.bgr.at<cv::Vec3b>(y, x)[c] = noisy(I, rng);
    }
  f.water.beta = {kBeta, kBeta, kBeta};
  f.water.B_inf = {kBinf, kBinf, kBinf};
  f.water.median_depth_m = 0.5 * (kNearM + kFarM);
  f.water.valid = true;
  return f;
}

// Standard deviation of the fine band (pixel - 3x3 mean) of a grey image in a rectangle.
double fine_sd(const cv::Mat& g, const cv::Rect& r) {
  cv::Mat f, m, d;
  g.convertTo(f, CV_32F);
  cv::blur(f, m, {3, 3});
  cv::subtract(f, m, d);
  cv::Scalar mean, sd;
  cv::meanStdDev(d(r), mean, sd);
  return sd[0];
}

double mean_abs_diff(const cv::Mat& a, const cv::Mat& b, const cv::Rect& r) {
  cv::Mat d;
  cv::absdiff(a(r), b(r), d);
  return cv::mean(d)[0];
}

// The tracker's image follows the restored luminance where the detail is
// sharp and the raw luminance (its noise at the fallback's gain, at the
// restored level) where the detail is blurred away and the restoration's gain
// of 7.4 would lift only noise; the texture's image is the same with and
// without it.
TEST(TrackSnr, FollowsTheRestoredLumaWhereDetailIsSharpAndTheRawWhereItIsNoise) {
  const int W = 256, H = 128;
  const HalfFrame f = sharp_near_blurred_far(W, H, 3);
  EnhanceOptions o;
  o.inversion = "clamp";
  PhysicalEnhancer plain(o);
  o.track_snr = 1.0;
  o.track_snr_gain = 1.0;
  PhysicalEnhancer snr(o);
  o.track_snr_gain = 2.0;
  PhysicalEnhancer snr2(o);
  plain.set_known_water(f.water);
  snr.set_known_water(f.water);
  snr2.set_known_water(f.water);
  const cv::Mat a = plain.enhance(f.bgr, f.depth), b = snr.enhance(f.bgr, f.depth);
  snr2.enhance(f.bgr, f.depth);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_TRUE(plain.track_gray().empty());
  const cv::Mat t = snr.track_gray();
  ASSERT_EQ(t.type(), CV_8UC1);
  ASSERT_EQ(t.size(), f.bgr.size());
  cv::Mat raw, restored;
  cv::cvtColor(f.bgr, raw, cv::COLOR_BGR2GRAY);
  cv::cvtColor(a, restored, cv::COLOR_BGR2GRAY);
  const cv::Rect near(16, 16, W / 2 - 48, H - 32), far(W / 2 + 32, 16, W / 2 - 48, H - 32);
  EXPECT_LT(mean_abs_diff(t, restored, near), 2.0);
  const double sd_raw = fine_sd(raw, far), sd_restored = fine_sd(restored, far), sd_t = fine_sd(t, far);
  EXPECT_GT(sd_restored, 1.6 * sd_raw);  // the restoration's gain on the noise kept at the blurred edges
  EXPECT_LT(sd_t, 1.25 * sd_raw);
  // With a fallback gain of 2 (below the restoration's 7.4 there) the raw noise is doubled.
  EXPECT_NEAR(fine_sd(snr2.track_gray(), far) / sd_raw, 2.0, 0.3);
  EXPECT_NEAR(cv::mean(t(far))[0], cv::mean(restored(far))[0], 3.0);
}

TEST(TrackSnr, CellRatioIsNearZeroOnNoiseAndHighOnTexture) {
  const int W = 128, H = 64;
  cv::Mat g(H, W, CV_8U);
  std::mt19937 rng(5);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) g.at<uchar>(y, x) = noisy(x < W / 2 ? 100.0 : ((x / 4 + y / 4) % 2 ? 160.0 : 60.0), rng);
  NoiseModel n;
  n.a[0] = 0.05;
  n.b[0] = 0.64;
  n.valid = true;
  const cv::Mat s = detail_snr_cells(g, n);
  ASSERT_EQ(s.size(), cv::Size(W / kSnrCellPx, H / kSnrCellPx));
  for (int y = 0; y < s.rows; ++y)
    for (int x = 0; x < s.cols; ++x) {
      if (x < s.cols / 2 - 1) {
        EXPECT_LT(s.at<float>(y, x), 0.5f) << x << "," << y;
      } else if (x >= s.cols / 2) {
        EXPECT_GT(s.at<float>(y, x), 50.0f) << x << "," << y;
      }
    }
}

// The weights move towards a new frame's by track_snr_smoothing per frame.
TEST(TrackSnr, WeightsAreSmoothedOverFrames) {
  const int W = 64, H = 64;
  cv::Mat flat(H, W, CV_8U), tex(H, W, CV_8U);
  std::mt19937 rng(9);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      flat.at<uchar>(y, x) = noisy(100.0, rng);
      tex.at<uchar>(y, x) = noisy((x / 4 + y / 4) % 2 ? 160.0 : 60.0, rng);
    }
  NoiseModel n;
  n.a[0] = 0.05;
  n.b[0] = 0.64;
  n.valid = true;
  cv::Mat bgr;
  cv::cvtColor(flat, bgr, cv::COLOR_GRAY2BGR);
  TrackSnrBlender m(TrackSnrOptions{1.0, 0.5, 1.0});
  m.make(flat, bgr, n);
  const double w0 = cv::mean(m.weights())[0];
  cv::cvtColor(tex, bgr, cv::COLOR_GRAY2BGR);
  m.make(tex, bgr, n);
  const double w1 = cv::mean(m.weights())[0];
  EXPECT_LT(w0, 0.3);
  EXPECT_NEAR(w1, 0.5 * w0 + 0.5 * 0.99, 0.05);
}

TEST(TrackSnr, RejectsBadInputAndConflictingOptions) {
  NoiseModel n;
  EXPECT_THROW(detail_snr_cells(cv::Mat(8, 8, CV_8U, cv::Scalar(1)), n), Error);
  n.valid = true;
  EXPECT_THROW(detail_snr_cells(cv::Mat(8, 8, CV_8UC3), n), Error);
  TrackSnrBlender m(TrackSnrOptions{1.0, 0.5, 1.0});
  EXPECT_THROW(m.make(cv::Mat(8, 8, CV_8U, cv::Scalar(1)), cv::Mat(9, 8, CV_8UC3), n), Error);
  EnhanceOptions o;
  o.track_snr = 1.0;
  o.track_noise_gain = 6.0;
  try {
    o.check();
    FAIL();
  } catch (const SettingsError& e) {
    EXPECT_NE(std::string(e.what()).find("Enhance.track_snr"), std::string::npos);
  }
}

}  // namespace
}  // namespace seamesh
