#include "seamesh/water/noise_estimate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

// A smooth image (horizontal ramp 20..230 DN plus a slow vertical wave, a
// few sharp bars as texture) with Poisson-Gaussian noise var = a I + b.
cv::Mat noisy_image(int type, double a, double b, unsigned seed) {
  const int W = 320, H = 240, nc = CV_MAT_CN(type);
  cv::Mat img(H, W, type);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (int y = 0; y < H; ++y) {
    uchar* p = img.ptr<uchar>(y);
    for (int x = 0; x < W; ++x)
      for (int c = 0; c < nc; ++c) {
        double v = 20 + 210.0 * x / W + 8 * std::sin(y / 15.0) + 10 * c;
        if ((x / 7) % 9 == 0) v = std::min(250.0, v + 60);  // texture: bars
        v += std::sqrt(a * v + b) * n01(rng);
        p[nc * x + c] = cv::saturate_cast<uchar>(std::lround(v));
      }
  }
  return img;
}

TEST(NoiseEstimate, RecoversShotAndReadNoiseOfAColourImage) {
  const double a = 0.05, b = 0.64;
  NoiseModel m = estimate_noise(noisy_image(CV_8UC3, a, b, 1), NoiseEstimateOptions{2, 40});
  ASSERT_TRUE(m.valid);
  for (int c = 0; c < 3; ++c) {
    // At mid grey the model's variance is within 20 % of the truth (rounding
    // to 8 bits adds 1/12 DN^2, part of the noise).
    EXPECT_NEAR(m.var(c, 128), a * 128 + b + 1.0 / 12, 0.2 * (a * 128 + b)) << c;
    EXPECT_NEAR(m.a[c], a, 0.02) << c;
  }
}

TEST(NoiseEstimate, SeparatesNoiseLevelsAndReadsGreyImages) {
  NoiseModel lo = estimate_noise(noisy_image(CV_8UC1, 0.0, 1.0, 2), NoiseEstimateOptions{2, 40});
  NoiseModel hi = estimate_noise(noisy_image(CV_8UC1, 0.0, 16.0, 3), NoiseEstimateOptions{2, 40});
  ASSERT_TRUE(lo.valid);
  ASSERT_TRUE(hi.valid);
  EXPECT_NEAR(lo.var(0, 128), 1.0 + 1.0 / 12, 0.35);
  EXPECT_NEAR(hi.var(0, 128), 16.0, 3.0);
  // A noise-free image reads (almost) no noise.
  NoiseModel none = estimate_noise(noisy_image(CV_8UC1, 0.0, 0.0, 4), NoiseEstimateOptions{2, 40});
  ASSERT_TRUE(none.valid);
  EXPECT_LT(none.var(0, 128), 0.2);
}

TEST(NoiseEstimate, RejectsWrongImages) {
  EXPECT_THROW(estimate_noise(cv::Mat()), Error);
  EXPECT_THROW(estimate_noise(cv::Mat(10, 10, CV_32FC1, cv::Scalar(0))), Error);
  EXPECT_FALSE(estimate_noise(cv::Mat(2, 2, CV_8UC3, cv::Scalar(0))).valid);
}

}  // namespace
}  // namespace seamesh
