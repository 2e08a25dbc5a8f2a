#include "seamesh/water/water_estimation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace seamesh {
namespace {

// exp(-b z) for each depth.
std::vector<double> decay(const std::vector<double>& z, double b) {
  std::vector<double> e;
  for (double zi : z) e.push_back(std::exp(-b * zi));
  return e;
}

std::vector<double> depths(int n, double z0, double z1) {
  std::vector<double> z;
  for (int i = 0; i < n; ++i) z.push_back(z0 + (z1 - z0) * i / (n - 1));
  return z;
}

TEST(WaterEstimation, FixedBetaFitRecoversVeilingLightAndDarkLevel) {
  const double beta = 0.45, A = 0.32, J_dark = 0.04;
  const std::vector<double> z = depths(12, 0.5, 6.0), e = decay(z, beta), w(z.size(), 1.0);
  std::vector<double> y;
  for (double ei : e) y.push_back(A + (J_dark - A) * ei);
  const BackscatterFit f = fit_fixed_beta(e, y, w, beta);
  EXPECT_EQ(f.beta, beta);
  EXPECT_NEAR(f.A, A, 1e-9);
  EXPECT_NEAR(f.sse, 0.0, 1e-18);
  // At a wrong attenuation the same data fit worse.
  EXPECT_GT(fit_fixed_beta(decay(z, 2 * beta), y, w, 2 * beta).sse, 1e-6);
  EXPECT_GT(fit_fixed_beta(decay(z, 0.5 * beta), y, w, 0.5 * beta).sse, 1e-6);
}

TEST(WaterEstimation, FixedBetaFitKeepsItsBounds) {
  // Data that want a veiling light above 1 and a negative dark level.
  const double beta = 0.5;
  const std::vector<double> z = depths(10, 0.5, 5.0), e = decay(z, beta), w(z.size(), 1.0);
  std::vector<double> y;
  for (double ei : e) y.push_back(1.3 - 1.5 * ei);
  const BackscatterFit f = fit_fixed_beta(e, y, w, beta);
  EXPECT_GE(f.A, 0.0);
  EXPECT_LE(f.A, 1.0);
  EXPECT_TRUE(std::isfinite(f.sse));
  // No weight: nothing to fit.
  EXPECT_TRUE(std::isinf(fit_fixed_beta(e, y, std::vector<double>(z.size(), 0.0), beta).sse));
}

TEST(WaterEstimation, RobustFitIgnoresBinsWithoutDarkObjects) {
  // Noisy dark samples; a third of the bins read backscatter plus object
  // signal (contaminated upwards), which the plain fit follows.
  const double beta = 0.6, A = 0.25, J_dark = 0.02;
  const std::vector<double> z = depths(30, 0.5, 6.0), e = decay(z, beta), w(z.size(), 1.0);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0 / 255.0);
  std::vector<double> y;
  for (size_t i = 0; i < z.size(); ++i) y.push_back(A + (J_dark - A) * e[i] + noise(rng) + (i % 3 == 1 ? 0.15 : 0.0));
  const BackscatterFit plain = fit_fixed_beta(e, y, w, beta);
  const BackscatterFit robust = fit_fixed_beta_robust(e, y, w, beta, 3.0 / 255.0);
  EXPECT_NEAR(robust.A, A, 0.01);
  EXPECT_GT(std::abs(plain.A - A), 3 * std::abs(robust.A - A));
}

// Bin means of a scene whose reflectance does not depend on range.
std::vector<double> bin_means(const std::vector<double>& z, double beta_B, double beta_D, double B_inf, double J) {
  std::vector<double> m;
  for (double zi : z) m.push_back(B_inf * (1 - std::exp(-beta_B * zi)) + J * std::exp(-beta_D * zi));
  return m;
}

TEST(WaterEstimation, DirectAttenuationIsShrunkTowardsTheBackscatterOne) {
  EnhanceOptions o;
  const std::vector<double> z = depths(10, 0.5, 4.0), w(z.size(), 100.0);
  const double beta_B = 0.4, B_inf = 0.2, J = 0.6;
  // Direct signal attenuated as the backscatter: the same beta.
  EXPECT_NEAR(direct_attenuation(z, w, bin_means(z, beta_B, beta_B, B_inf, J), beta_B, B_inf, o), beta_B, 1e-6);
  // Attenuated faster: between the two (the prior pulls it back).
  const double faster = direct_attenuation(z, w, bin_means(z, beta_B, 0.8, B_inf, J), beta_B, B_inf, o);
  EXPECT_GT(faster, beta_B);
  EXPECT_LT(faster, 0.8);
  // Fewer than 3 bins with a measurable direct signal: beta_B.
  const std::vector<double> z2 = {1.0, 2.0};
  EXPECT_EQ(direct_attenuation(z2, {1.0, 1.0}, bin_means(z2, beta_B, 0.8, B_inf, J), beta_B, B_inf, o), beta_B);
}

// A scene under a known water: reflectances of all brightness (some black
// in every depth range), depths 1..10 m (the backscatter near saturation
// at range in every channel), formed with the bounded direct
// transmission the estimator assumes by default.
void water_scene(const std::array<double, 3>& beta, const std::array<double, 3>& B_inf, cv::Mat* bgr, cv::Mat* depth) {
  const int W = 320, H = 240;
  *bgr = cv::Mat(H, W, CV_8UC3);
  *depth = cv::Mat(H, W, CV_32F);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> refl(0.0, 1.0);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double z = 1.0 + 9.0 * (x + 0.37 * y) / (W + 0.37 * H);
      depth->at<float>(y, x) = static_cast<float>(z);
      const bool black = (x / 4 + y / 4) % 7 == 0;
      cv::Vec3b& px = bgr->at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) {  // RGB
        const double J = black ? 0.0 : refl(rng);
        const double I = J * bounded_direct_transmission(beta[c], z) + B_inf[c] * (1 - std::exp(-beta[c] * z));
        px[2 - c] = cv::saturate_cast<uchar>(255.0 * I);
      }
    }
}

TEST(WaterEstimation, EstimateRecoversAKnownWater) {
  const std::array<double, 3> beta{0.6, 0.35, 0.3}, B_inf{0.08, 0.35, 0.45};
  cv::Mat bgr, depth;
  water_scene(beta, B_inf, &bgr, &depth);
  const WaterEstimate w = estimate_water(bgr, depth, EnhanceOptions{});
  ASSERT_TRUE(w.valid);
  EXPECT_TRUE(w.fs_bounded);
  EXPECT_NEAR(w.median_depth_m, 5.5, 0.3);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(w.B_inf[c], B_inf[c], 0.04) << "channel " << c;
    EXPECT_NEAR(w.beta[c], beta[c], 0.35 * beta[c]) << "channel " << c;
    EXPECT_EQ(w.beta_D[c], w.beta[c]);  // direct_attenuation: shared
  }
}

TEST(WaterEstimation, PoolKeepsTheLastFramesAndRefusesFramesWithoutDepth) {
  cv::Mat bgr, depth;
  water_scene({0.6, 0.25, 0.2}, {0.08, 0.35, 0.45}, &bgr, &depth);
  EnhanceOptions o;
  o.pool_frames = 2;
  WaterPool pool;
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(estimate_water(bgr, depth, o, &pool).valid);
  EXPECT_EQ(pool.frames.size(), 2u);
  EXPECT_EQ(pool.far_colour.size(), 2u);
  // The same frame pooled gives the same water as the frame alone.
  const WaterEstimate alone = estimate_water(bgr, depth, o), pooled = estimate_water(bgr, depth, o, &pool);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(pooled.B_inf[c], alone.B_inf[c], 1e-9);
  // No valid depth: no estimate, and the pool is left alone.
  const cv::Mat none(depth.size(), CV_32F, cv::Scalar(0));
  EXPECT_FALSE(estimate_water(bgr, none, o, &pool).valid);
  EXPECT_EQ(pool.frames.size(), 2u);
}

}  // namespace
}  // namespace seamesh
