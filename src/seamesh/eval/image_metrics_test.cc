#include "seamesh/eval/image_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"

namespace seamesh {
namespace {

cv::Mat texture(int w, int h, uint64_t seed) { return testing::random_texture(w, h, seed, 1.2); }

TEST(ImageMetrics, PsnrKnownValues) {
  cv::Mat a(32, 32, CV_8UC3, cv::Scalar(100, 100, 100)), b(32, 32, CV_8UC3, cv::Scalar(110, 110, 110));
  EXPECT_TRUE(std::isinf(psnr(a, a)));
  EXPECT_NEAR(psnr(a, b), 10 * std::log10(255.0 * 255.0 / 100.0), 1e-9);
  // The mask selects the pixels: differences only outside it do not count.
  cv::Mat c = a.clone();
  c(cv::Rect(0, 0, 8, 8)).setTo(cv::Scalar(0, 0, 0));
  cv::Mat mask(32, 32, CV_8U, cv::Scalar(255));
  mask(cv::Rect(0, 0, 8, 8)).setTo(0);
  EXPECT_TRUE(std::isinf(psnr(a, c, mask)));
  EXPECT_FALSE(std::isinf(psnr(a, c)));
  EXPECT_THROW(psnr(a, cv::Mat(16, 16, CV_8UC3)), Error);
}

TEST(ImageMetrics, SsimSanity) {
  cv::Mat a = texture(64, 64, 1);
  EXPECT_NEAR(ssim(a, a), 1.0, 1e-12);
  cv::Mat noisy = a.clone(), n(a.size(), CV_8UC3);
  cv::RNG(2).fill(n, cv::RNG::UNIFORM, 0, 40);
  noisy += n;
  double s = ssim(a, noisy);
  EXPECT_LT(s, 0.95);
  EXPECT_GT(s, 0.0);
  EXPECT_NEAR(s, ssim(noisy, a), 1e-12);
  // Two constant images: the luminance term alone, (2 u v + C1) / (u^2 + v^2 + C1).
  cv::Mat u(32, 32, CV_8UC1, cv::Scalar(100)), v(32, 32, CV_8UC1, cv::Scalar(150));
  const double C1 = std::pow(0.01 * 255, 2);
  EXPECT_NEAR(ssim(u, v), (2 * 100 * 150 + C1) / (100 * 100 + 150 * 150 + C1), 1e-9);
  // Masked: only the unmasked part differs.
  cv::Mat b = a.clone();
  b(cv::Rect(0, 0, 32, 64)).setTo(cv::Scalar(0, 0, 0));
  cv::Mat mask(a.size(), CV_8U, cv::Scalar(0));
  mask(cv::Rect(48, 0, 16, 64)).setTo(255);
  EXPECT_NEAR(ssim(a, b, mask), 1.0, 1e-9);
}

TEST(ImageMetrics, NoReferenceMetricsPreferContrastAndColour) {
  cv::Mat grey(64, 64, CV_8UC3, cv::Scalar(128, 128, 128));
  UiqmParts g = uiqm_parts(grey);
  EXPECT_NEAR(g.uicm, 0.0, 1e-9);
  EXPECT_NEAR(g.uism, 0.0, 1e-9);
  EXPECT_NEAR(g.uiconm, 0.0, 1e-9);
  EXPECT_NEAR(uciqe(grey), 0.0, 1e-4);
  cv::Mat tex = texture(128, 128, 3), hazy;
  cv::addWeighted(tex, 0.3, cv::Mat(tex.size(), CV_8UC3, cv::Scalar(180, 140, 40)), 0.7, 0, hazy);
  EXPECT_GT(uiqm(tex), uiqm(hazy));
  EXPECT_GT(uciqe(tex), uciqe(hazy));
}

}  // namespace
}  // namespace seamesh
