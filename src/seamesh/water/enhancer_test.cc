#include "seamesh/water/enhancer.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <tuple>

#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"
#include "seamesh/eval/image_metrics.h"
#include "seamesh/io/dataset.h"
#include "seamesh/water/degrade.h"
#include "seamesh/water/physical_enhancer.h"
#include "seamesh/water/track_image.h"

namespace seamesh {
namespace {

namespace fs = std::filesystem;

EnhanceOptions with_method(const std::string& m) {
  EnhanceOptions o;
  o.method = m;
  return o;
}

std::string dnnet_model() { return testing::shared_models_dir() + "/dnnet/dnnet_uieb_n1_opset11.onnx"; }

// A textured scene with depth rising from 1 m to 4 m across the image.
std::pair<cv::Mat, cv::Mat> synthetic_scene(int w, int h) {
  cv::Mat img(h, w, CV_8UC3);
  cv::RNG rng(11);
  rng.fill(img, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(img, img, cv::Size(9, 9), 2.0);
  cv::normalize(img, img, 5, 250, cv::NORM_MINMAX);
  cv::Mat depth(h, w, CV_32F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) depth.at<float>(y, x) = 1.f + 3.f * x / (w - 1) + 0.5f * y / (h - 1);
  return {img, depth};
}

// A grey frame of reflectance J(x) (one value for all channels, constant
// down each column) at range z in water of attenuation beta and veiling light
// B_inf (no light, no forward scatter), with seeded Poisson-Gaussian sensor
// noise (variance 0.05 I + 0.64 DN^2); and the water that made it, for
// set_known_water.
struct NoisyFlatWater {
  cv::Mat degraded, depth;
  WaterEstimate water;
};
NoisyFlatWater noisy_flat_water(int W, int H, double beta, double z, double B_inf,
                                const std::function<double(int)>& J_of_x, unsigned seed) {
  const double t = std::exp(-beta * z);
  NoisyFlatWater f{cv::Mat(H, W, CV_8UC3), cv::Mat(H, W, CV_32F, cv::Scalar(z)), {}};
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      for (int c = 0; c < 3; ++c) {
        const double I = 255.0 * (J_of_x(x) * t + B_inf * (1 - t));
        f.degraded.at<cv::Vec3b>(y, x)[c] =
            cv::saturate_cast<uchar>(std::lround(I + std::sqrt(0.05 * I + 0.64) * n01(rng)));
      }
  f.water.beta = {beta, beta, beta};
  f.water.B_inf = {B_inf, B_inf, B_inf};
  f.water.median_depth_m = z;
  f.water.valid = true;
  return f;
}

// The frame inverted with its known water, plainly (denoise 0) and with the
// denoise options `den_o`; checks that the denoise found the sensor noise.
// Both with the clamped inversion: these tests are about the denoise, and
// the Wiener shrink towards the scene's mean would move the flat levels.
std::pair<cv::Mat, cv::Mat> plain_and_denoised(const NoisyFlatWater& f, EnhanceOptions den_o) {
  den_o.inversion = "clamp";
  EnhanceOptions plain_o;
  plain_o.denoise = 0;
  plain_o.inversion = "clamp";
  PhysicalEnhancer plain(plain_o), den(den_o);
  plain.set_known_water(f.water);
  den.set_known_water(f.water);
  cv::Mat a = plain.enhance(f.degraded, f.depth), b = den.enhance(f.degraded, f.depth);
  EXPECT_TRUE(den.noise().valid);
  return {a, b};
}

TEST(Enhancer, FactoryRejectsUnknownMethodsAndMissingModels) {
  try {
    make_enhancer(with_method("sharpen"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("sharpen"), std::string::npos);
  }
  try {
    make_enhancer(with_method("onnx:/nonexistent/model.onnx"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/model.onnx"), std::string::npos);
  }
  for (auto m : {"none", "physical", "classic"}) EXPECT_EQ(make_enhancer(with_method(m))->name(), m);
  EXPECT_TRUE(make_enhancer(with_method("physical"))->needs_depth());
  EXPECT_FALSE(make_enhancer(with_method("classic"))->needs_depth());
}

TEST(Enhancer, SettingsAreChecked) {
  Settings s = Settings::from_string("%YAML:1.0\nEnhance.method: \"classic\"\nEnhance.clahe_clip: 3.5\n", "t.yaml");
  EnhanceOptions o = read_enhance_options(s);
  EXPECT_EQ(o.method, "classic");
  EXPECT_DOUBLE_EQ(o.clahe_clip, 3.5);
  EXPECT_EQ(o.estimate_every, 10);
  Settings bad = Settings::from_string("%YAML:1.0\nEnhance.white_balance: 2.0\n", "bad.yaml");
  try {
    read_enhance_options(bad);
    FAIL();
  } catch (const SettingsError& e) {
    EXPECT_NE(std::string(e.what()).find("Enhance.white_balance"), std::string::npos);
  }
}

TEST(Enhancer, ExampleSettingsFileHoldsEveryKeyAtItsDefault) {
  Settings s = Settings::load(std::string(SEAMESH_SETTINGS_DIR) + "/water_example.yaml");
  const EnhanceOptions o = read_enhance_options(s), d;
  const TrackImageOptions to = read_track_image_options(s), td;
  EXPECT_TRUE(s.unused_keys().empty());
  EXPECT_EQ(to.mode, td.mode);
  EXPECT_EQ(to.every, td.every);
  EXPECT_DOUBLE_EQ(to.lo_quantile, td.lo_quantile);
  EXPECT_DOUBLE_EQ(to.max_gain, td.max_gain);
  EXPECT_DOUBLE_EQ(to.smoothing, td.smoothing);
  EXPECT_EQ(o.method, d.method);
  EXPECT_EQ(o.forward_scatter_rule, d.forward_scatter_rule);
  EXPECT_EQ(o.direct_attenuation, d.direct_attenuation);
  EXPECT_EQ(o.estimate_every, d.estimate_every);
  EXPECT_EQ(o.estimate_stride, d.estimate_stride);
  EXPECT_EQ(o.depth_bins, d.depth_bins);
  EXPECT_EQ(o.pool_frames, d.pool_frames);
  EXPECT_EQ(o.clahe_tiles, d.clahe_tiles);
  for (auto [a, b] : {std::pair{o.smoothing, d.smoothing}, {o.dark_quantile, d.dark_quantile},
                      {o.min_transmission, d.min_transmission}, {o.white_balance, d.white_balance},
                      {o.denoise, d.denoise}, {o.denoise_margin, d.denoise_margin},
                      {o.denoise_margin_coarse, d.denoise_margin_coarse}, {o.track_noise_gain, d.track_noise_gain},
                      {o.track_snr, d.track_snr}, {o.track_snr_smoothing, d.track_snr_smoothing},
                      {o.track_snr_gain, d.track_snr_gain},
                      {o.forward_scatter, d.forward_scatter},
                      {o.forward_scatter_share, d.forward_scatter_share}, {o.beta_min, d.beta_min},
                      {o.beta_max, d.beta_max}, {o.stretch_quantile, d.stretch_quantile}, {o.max_gain, d.max_gain},
                      {o.clahe_clip, d.clahe_clip}})
    EXPECT_DOUBLE_EQ(a, b);
  // Every key the reader knows is in the file (none missing from the example).
  const std::string text = [] {
    std::ifstream in(std::string(SEAMESH_SETTINGS_DIR) + "/water_example.yaml");
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  for (const char* k : {"method", "estimate_every", "smoothing", "estimate_stride", "depth_bins", "dark_quantile",
                        "pool_frames", "beta_min", "beta_max", "forward_scatter", "forward_scatter_rule", "forward_scatter_share", "direct_attenuation", "min_transmission", "inversion", "denoise",
                        "denoise_margin", "denoise_margin_coarse", "track_noise_gain", "track_snr",
                        "track_snr_smoothing", "track_snr_gain",
                        "white_balance", "stretch_quantile", "max_gain", "clahe_clip", "clahe_tiles"})
    EXPECT_NE(text.find(std::string("Enhance.") + k + ":"), std::string::npos) << k;
}

TEST(Enhancer, PreservesSizeForEveryBackend) {
  auto [img, depth] = synthetic_scene(101, 77);
  for (auto m : {"none", "physical", "classic"}) {
    auto e = make_enhancer(with_method(m));
    for (int i = 0; i < 3; ++i) {
      cv::Mat out = e->enhance(img, depth);
      EXPECT_EQ(out.size(), img.size()) << m;
      EXPECT_EQ(out.type(), CV_8UC3) << m;
    }
  }
  EnhanceOptions o = with_method("classic");
  o.clahe_clip = 2.0;
  auto e = make_enhancer(o);
  cv::Mat out = e->enhance(img, cv::Mat());
  EXPECT_EQ(out.size(), img.size());
  // CLAHE raises local contrast of a flat-ish image.
  cv::Mat flat;
  cv::addWeighted(img, 0.2, cv::Mat(img.size(), CV_8UC3, cv::Scalar(90, 140, 60)), 0.8, 0, flat);
  cv::Scalar m0, s0, m1, s1;
  cv::meanStdDev(flat, m0, s0);
  cv::meanStdDev(make_enhancer(o)->enhance(flat, cv::Mat()), m1, s1);
  EXPECT_GT(s1[1], s0[1]);
}

TEST(Enhancer, PhysicalRefusesImagesWithoutDepth) {
  auto e = make_enhancer(with_method("physical"));
  cv::Mat img(48, 64, CV_8UC3, cv::Scalar(10, 120, 60));
  try {
    e->enhance(img, cv::Mat());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs depth"), std::string::npos);
  }
  cv::Mat wrong(10, 10, CV_32F, cv::Scalar(1.f));
  EXPECT_THROW(e->enhance(img, wrong), Error);
}

TEST(Enhancer, PhysicalRecoversSyntheticWater) {
  auto [img, depth] = synthetic_scene(320, 240);
  for (const char* type : {"5", "7"}) {
    WaterParams p = water_preset(type);
    p.range_scale = 1.5;
    cv::Mat deg = degrade_image(img, depth, p, 1);
    auto e = make_enhancer(with_method("physical"));
    cv::Mat out = e->enhance(deg, depth);
    // One frame, no pooling: the fit is least constrained here; the
    // sequence figures come from water_bench.
    EXPECT_GT(psnr(out, img), psnr(deg, img)) << "type " << type;
    EXPECT_GT(ssim(out, img), ssim(deg, img) + 0.1) << "type " << type;
  }
}

TEST(Enhancer, DirectTransmissionCountsForwardScatter) {
  EXPECT_DOUBLE_EQ(direct_transmission(0.4, 0.0, 3.0), std::exp(-1.2));
  EXPECT_DOUBLE_EQ(direct_transmission(0.4, 0.2, 0.0), 1.0);
  // Forward scatter adds exp(-bz) (exp(-Gz) - exp(-bz)) for G < beta, nothing for G >= beta.
  EXPECT_NEAR(direct_transmission(0.4, 0.2, 3.0), std::exp(-1.2) * (1 + std::exp(-0.6) - std::exp(-1.2)), 1e-12);
  EXPECT_DOUBLE_EQ(direct_transmission(0.4, 0.5, 3.0), std::exp(-1.2));
}

TEST(Enhancer, BoundedTransmissionIsWithinItsFactorOfEveryForwardScatter) {
  // For any G in [0, beta] the true transmission is within sqrt(2 - t) of the
  // bounded one, and the two ends are exactly that far.
  for (double z : {0.5, 2.0, 6.0}) {
    const double beta = 0.45, t = std::exp(-beta * z), f = std::sqrt(2 - t);
    const double b = bounded_direct_transmission(beta, z);
    for (double G = 1e-12; G <= beta + 1e-9; G += beta / 8) {
      const double r = direct_transmission(beta, G, z) / b;
      EXPECT_LE(r, f + 1e-12) << "z " << z << " G " << G;
      EXPECT_GE(r, 1 / f - 1e-12) << "z " << z << " G " << G;
    }
    EXPECT_NEAR(direct_transmission(beta, beta, z) / b, 1 / f, 1e-12);
    // G -> 0 is the strongest forward scatter (G = 0 itself means none here).
    EXPECT_NEAR(direct_transmission(beta, 1e-12, z) / b, f, 1e-9);
  }
}

TEST(Enhancer, GainTransmissionSpansNoneToTheStrongestForwardScatter) {
  for (double z : {0.5, 2.0, 6.0}) {
    const double beta = 0.45, t = std::exp(-beta * z);
    EXPECT_DOUBLE_EQ(gain_direct_transmission(beta, z, 0.0), t);
    EXPECT_NEAR(gain_direct_transmission(beta, z, 0.5), bounded_direct_transmission(beta, z), 1e-12);
    EXPECT_NEAR(gain_direct_transmission(beta, z, 1.0), direct_transmission(beta, 1e-12, z), 1e-9);
    EXPECT_LT(gain_direct_transmission(beta, z, 0.25), gain_direct_transmission(beta, z, 0.5));
    EXPECT_GT(gain_direct_transmission(beta, z, 0.25), t);
  }
  EXPECT_DOUBLE_EQ(gain_direct_transmission(0.45, 0.0, 0.7), 1.0);
}

TEST(Enhancer, ForwardScatterShareSetsTheRestoredBrightness) {
  // Water without a forward-scatter gain (the psf family, noise off): the
  // share is what the restoration divides by, so assuming half the strongest
  // gain leaves the frame darker than assuming none, and the share is what
  // the estimate records.
  const std::string dir = testing::shared_data_dir() + "/tum_fr1_rpy_150";
  SEAMESH_REQUIRE_DATA(dir + "/rgb.txt");
  const RgbdFrame f = open_dataset(dir)->load(1);
  WaterParams p = water_preset("7");
  p.model = water_model_from_name("psf");
  p.range_scale = 2.0;
  p.shot_dn2_per_dn = p.read_sigma_dn = 0;
  const cv::Mat deg = degrade_image(f.color, f.depth_m, p, 3);
  double mean_out[3] = {0, 0, 0};
  const double shares[3] = {0.0, 0.25, 0.5};
  for (int k = 0; k < 3; ++k) {
    EnhanceOptions o = with_method("physical");
    o.forward_scatter_share = shares[k];
    PhysicalEnhancer e(o);
    const cv::Mat out = e.enhance(deg, f.depth_m);
    EXPECT_DOUBLE_EQ(e.estimate().fs_phi, shares[k]);
    mean_out[k] = cv::mean(out).dot(cv::Scalar(1, 1, 1));
  }
  EXPECT_GT(mean_out[0], mean_out[1]);
  EXPECT_GT(mean_out[1], mean_out[2]);
  // Less gain assumed brings this water's restoration nearer the clean frame.
  const double clean = cv::mean(f.color).dot(cv::Scalar(1, 1, 1));
  EXPECT_LT(std::abs(mean_out[0] - clean), std::abs(mean_out[2] - clean));
  EnhanceOptions bad = with_method("physical");
  bad.forward_scatter_share = 1.5;
  EXPECT_THROW(bad.check(), SettingsError);
}

TEST(Enhancer, DepthHolesFollowTheSurroundingDepth) {
  // A uniform grey wall whose depth rises across the frame, with a wide
  // square of missing depth. Inside the hole the gain follows a smooth fill
  // of the depth around it (harmonic, so a linear ramp is filled exactly), so
  // the restoration there matches the one made with the true depth; a fill
  // made of 8x8 blocks shows their edges.
  const int W = 160, H = 120;
  cv::Mat depth(H, W, CV_32F), img(H, W, CV_8UC3, cv::Scalar(120, 120, 120));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) depth.at<float>(y, x) = 1.0f + 3.0f * x / W + 1.0f * y / H;
  WaterParams p = water_preset("7");
  p.shot_dn2_per_dn = p.read_sigma_dn = 0;
  const cv::Mat deg = degrade_image(img, depth, p, 1);
  cv::Mat holed = depth.clone();
  holed(cv::Rect(40, 20, 80, 80)).setTo(std::numeric_limits<float>::quiet_NaN());
  EnhanceOptions o;
  o.denoise = 0;
  // The gain the 2 DN bound was set for (a lower share raises the gain, and
  // the fill's sub-DN depth error with it).
  o.forward_scatter_share = 0.5;
  PhysicalEnhancer e(o);
  const cv::Mat full = e.enhance(deg, depth);  // the water from the full depth, then kept
  const cv::Mat out = e.enhance(deg, holed);
  cv::Mat diff;
  cv::absdiff(out(cv::Rect(40, 20, 80, 80)), full(cv::Rect(40, 20, 80, 80)), diff);
  double worst = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
  EXPECT_LE(worst, 2.0);
}

TEST(Enhancer, KnownWaterInvertsTheDegradation) {
  // With the true water (forward scatter included) and no sensor noise the
  // inversion undoes the degradation up to the forward-scatter blur and
  // rounding; without the forward-scatter term it leaves the image too bright.
  auto [img, depth] = synthetic_scene(160, 120);
  WaterParams p = water_preset("5");
  p.range_scale = 1.5;
  p.shot_dn2_per_dn = p.read_sigma_dn = 0;
  cv::Mat deg = degrade_image(img, depth, p, 1);
  EnhanceOptions o;
  o.denoise = 0;
  o.min_transmission = 0.01;
  o.inversion = "clamp";
  WaterEstimate w;
  for (int c = 0; c < 3; ++c) {
    w.beta[c] = p.beta[c] * p.range_scale;  // per metre of the depth given
    w.B_inf[c] = p.B_inf[c];
  }
  w.fs_G = p.G * p.range_scale;
  w.median_depth_m = 2.5;
  w.valid = true;
  PhysicalEnhancer with_fs(o), without_fs(o);
  with_fs.set_known_water(w);
  w.fs_G = 0;
  without_fs.set_known_water(w);
  const double p_fs = psnr(with_fs.enhance(deg, depth), img), p_no = psnr(without_fs.enhance(deg, depth), img);
  EXPECT_GT(p_fs, 30.0);
  EXPECT_GT(p_fs, p_no + 8.0);
  EXPECT_GT(cv::mean(without_fs.enhance(deg, depth))[1], cv::mean(img)[1] * 1.1);
  w.valid = false;
  EXPECT_THROW(with_fs.set_known_water(w), Error);
}

// The Wiener inversion: the plain one where the channel is well measured,
// the scene's mean where it is extinct, and a bounded gain in between.
TEST(Enhancer, WienerInversionTendsToTheMeanAtExtinction) {
  EnhanceOptions o;
  o.inversion = "wiener";
  const double t0 = o.min_transmission, mu = 0.4, J = 0.7, B = 0.3;
  for (double t : {0.9, 0.6}) {
    const Inversion v = inversion_at(t, B, mu, o);
    EXPECT_NEAR(v.gain * (t * J + B) - v.offset, J, 0.03 * J / (t * t)) << t;
  }
  const Inversion far = inversion_at(1e-4, B, mu, o);
  EXPECT_NEAR(far.gain * (1e-4 * J + B) - far.offset, mu, 1e-3);
  for (double t = 1e-3; t < 1; t *= 1.3) EXPECT_LE(inversion_at(t, B, mu, o).gain, 1 / (2 * t0) + 1e-9) << t;
  o.inversion = "clamp";
  const Inversion c = inversion_at(0.05, B, mu, o);
  EXPECT_DOUBLE_EQ(c.gain, 1 / t0);
  EXPECT_DOUBLE_EQ(c.offset, B / t0);
}

TEST(Enhancer, PhysicalDenoiseRemovesAmplifiedNoiseAndKeepsAStepEdge) {
  // A grey step (left 0.3, right 0.6 of full scale) at 3 m in water of
  // beta 0.5 / m: transmission 0.22, gain 4.5, so the inversion multiplies
  // the sensor noise (var 0.05 I + 0.64 DN^2) by 4.5. The denoise must take
  // most of it out of the flat halves and keep the step.
  const int W = 160, H = 120;
  const NoisyFlatWater f = noisy_flat_water(W, H, 0.5, 3.0, 0.3, [&](int x) { return x < W / 2 ? 0.3 : 0.6; }, 7);
  const auto [a, b] = plain_and_denoised(f, EnhanceOptions{});
  // Flat halves, 8 px from the edge and the border.
  auto stats = [&](const cv::Mat& img, int x0, int x1) {
    cv::Mat g;
    cv::cvtColor(img(cv::Rect(x0, 8, x1 - x0, H - 16)), g, cv::COLOR_BGR2GRAY);
    cv::Scalar m, sd;
    cv::meanStdDev(g, m, sd);
    return std::pair{m[0], sd[0]};
  };
  for (auto [x0, x1, J] : {std::tuple{8, W / 2 - 8, 0.3}, std::tuple{W / 2 + 8, W - 8, 0.6}}) {
    auto [ma, sa] = stats(a, x0, x1);
    auto [mb, sb] = stats(b, x0, x1);
    EXPECT_GT(sa, 6.0);        // the plain inversion amplifies the noise
    EXPECT_LT(sb, 0.35 * sa);  // the denoise removes most of it
    EXPECT_NEAR(mb, 255.0 * J, 3.0);
    EXPECT_NEAR(ma, 255.0 * J, 3.0);
  }
  // The step stays sharp: over the mean row profile, the rise from 10 % to
  // 90 % of the step takes at most 2 px (a 5x5 mean would take 4).
  cv::Mat g, prof;
  cv::cvtColor(b, g, cv::COLOR_BGR2GRAY);
  cv::reduce(g(cv::Rect(0, 8, W, H - 16)), prof, 0, cv::REDUCE_AVG, CV_32F);
  const float lo = 255.f * 0.3f, hi = 255.f * 0.6f;
  int x10 = -1, x90 = -1;
  for (int x = W / 2 - 8; x < W / 2 + 8; ++x) {
    if (x10 < 0 && prof.at<float>(x) > lo + 0.1f * (hi - lo)) x10 = x;
    if (x90 < 0 && prof.at<float>(x) > lo + 0.9f * (hi - lo)) x90 = x;
  }
  ASSERT_GE(x10, 0);
  ASSERT_GE(x90, 0);
  EXPECT_LE(x90 - x10, 2);
}

// The tracker's image (Enhance.track_noise_gain): on a far, hazy flat frame
// (transmission 0.22, gain 4.5) each channel's gain is capped at 2, so the
// tracker's noise is at most twice the raw luma's and its level 2 / 4.5 of the
// restored one, while the texture's image is the same as without the cap.
TEST(Enhancer, PhysicalTrackerImageBoundsTheNoiseGainAndLeavesTheTexture) {
  const int W = 160, H = 120;
  const NoisyFlatWater f = noisy_flat_water(W, H, 0.5, 3.0, 0.3, [](int) { return 0.7; }, 9);
  EnhanceOptions o;
  o.denoise = 0;
  o.inversion = "clamp";
  PhysicalEnhancer full(o);
  o.track_noise_gain = 2.0;
  PhysicalEnhancer capped(o);
  full.set_known_water(f.water);
  capped.set_known_water(f.water);
  const cv::Mat a = full.enhance(f.degraded, f.depth), b = capped.enhance(f.degraded, f.depth);
  EXPECT_TRUE(full.track_gray().empty());
  const cv::Mat t = capped.track_gray();
  ASSERT_EQ(t.type(), CV_8UC1);
  ASSERT_EQ(t.size(), f.degraded.size());
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  auto stats = [](const cv::Mat& g) {
    cv::Scalar m, sd;
    cv::meanStdDev(g, m, sd);
    return std::pair{m[0], sd[0]};
  };
  cv::Mat raw_luma, enh_luma;
  cv::cvtColor(f.degraded, raw_luma, cv::COLOR_BGR2GRAY);
  cv::cvtColor(a, enh_luma, cv::COLOR_BGR2GRAY);
  const auto [mr, sr] = stats(raw_luma);
  const auto [me, se] = stats(enh_luma);
  const auto [mt, st] = stats(t);
  EXPECT_GT(se, 3.5 * sr);         // the texture's gain of 4.5 on the noise
  EXPECT_LT(st, 2.0 * sr * 1.15);  // the tracker's, at most the cap of 2
  EXPECT_GT(st, 1.5 * sr);
  EXPECT_NEAR(mt, me * 2.0 * std::exp(-0.5 * 3.0), 2.0);
}

TEST(Enhancer, PhysicalDenoiseTakesTheCoarseBandFromItsOwnEnergy) {
  // A grey zigzag (ramps of 20 px between 0.05 and 0.95 of full scale) at
  // 1.4 m in water of beta 0.5 / m (gain 2), with sensor noise. A ramp
  // carries a large 7x7 variance (about 130 DN^2 in the degraded frame,
  // above the coarse margin times the noise) but no energy in the coarse
  // band (3x3 minus 5x5 mean): the band's amplified noise must go while the
  // ramps stay. The fine band's margin is set out of reach so that the
  // coarse band alone is seen.
  const int W = 200, H = 120, half = 20;
  const double beta = 0.5, z = 1.4, Binf = 0.3;
  auto J_of = [&](int x) {
    const int k = x % (2 * half);
    return 0.05 + 0.9 * (k < half ? k : 2 * half - k) / half;
  };
  EnhanceOptions den_o;
  den_o.denoise_margin = 100;
  const auto [a, b] = plain_and_denoised(noisy_flat_water(W, H, beta, z, Binf, J_of, 11), den_o);
  // Error against the noise-free restoration, its coarse band, on the ramps
  // 6 px or more from a turn (the 5x5 mean and the 7x7 window clear of it)
  // and 8 px from the border.
  auto err = [&](const cv::Mat& img) {
    cv::Mat g, e(H, W, CV_32F), m3, m5;
    cv::cvtColor(img, g, cv::COLOR_BGR2GRAY);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) e.at<float>(y, x) = g.at<uchar>(y, x) - 255.f * static_cast<float>(J_of(x));
    cv::blur(e, m3, cv::Size(3, 3));
    cv::blur(e, m5, cv::Size(5, 5));
    double band = 0, bias = 0;
    int n = 0;
    for (int y = 8; y < H - 8; ++y)
      for (int x = 8; x < W - 8; ++x) {
        const int k = x % half;
        if (k < 6 || k > half - 6) continue;
        const double d = m3.at<float>(y, x) - m5.at<float>(y, x);
        band += d * d;
        bias += e.at<float>(y, x);
        ++n;
      }
    return std::pair{band / n, bias / n};
  };
  auto [band_a, bias_a] = err(a);
  auto [band_b, bias_b] = err(b);
  EXPECT_GT(band_a, 0.5);           // the plain inversion amplifies the band's noise (gain 2)
  EXPECT_LT(band_b, 0.2 * band_a);  // the denoise removes most of it (weighting the band by the 7x7 variance: 0.32)
  EXPECT_NEAR(bias_a, 0.0, 3.0);    // the ramps stay
  EXPECT_NEAR(bias_b, 0.0, 3.0);
}

TEST(Enhancer, PhysicalEstimateIsStableOverTime) {
  auto [img, depth] = synthetic_scene(160, 120);
  WaterParams p = water_preset("5");
  p.range_scale = 1.5;
  PhysicalEnhancer e(EnhanceOptions{});
  e.enhance(degrade_image(img, depth, p, 1), depth);
  auto first = e.estimate();
  for (int i = 2; i < 25; ++i) e.enhance(degrade_image(img, depth, p, i), depth);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(e.estimate().beta[c], first.beta[c], 0.2 * first.beta[c] + 0.02);
}

TEST(Enhancer, PhysicalImprovesARealDegradedTumFrame) {
  const std::string dir = testing::shared_data_dir() + "/tum_fr1_rpy_150";
  SEAMESH_REQUIRE_DATA(dir + "/rgb.txt");
  const auto ds = open_dataset(dir);
  ASSERT_GE(ds->size(), 2u);
  const RgbdFrame f = ds->load(1);
  for (const char* type : {"5", "7"}) {
    WaterParams p = water_preset(type);
    p.range_scale = 2.5;
    auto e = make_enhancer(with_method("physical"));
    cv::Mat deg = degrade_image(f.color, f.depth_m, p, 3);
    cv::Mat out = e->enhance(deg, f.depth_m);
    EXPECT_GT(psnr(out, f.color), psnr(deg, f.color) + 3.0) << "type " << type;
    EXPECT_GT(ssim(out, f.color), ssim(deg, f.color)) << "type " << type;
  }
}

// Negligible water leaves the image alone: on real frames taken in air the
// backscatter the fit finds is no more significant than the scatter of the
// darkest samples, so the restoration's weight is 0 and the output is the
// input (up to rounding).
TEST(Enhancer, PhysicalIsTheIdentityOnCleanRealFrames) {
  const std::string dir = testing::shared_data_dir() + "/tum_fr1_rpy_150";
  SEAMESH_REQUIRE_DATA(dir + "/rgb.txt");
  const auto ds = open_dataset(dir);
  ASSERT_GE(ds->size(), 90u);
  PhysicalEnhancer e(with_method("physical"));
  for (size_t i = 0; i < 90; ++i) {
    const RgbdFrame f = ds->load(i);
    const cv::Mat out = e.enhance(f.color, f.depth_m);
    if (i % 15) continue;
    ASSERT_TRUE(e.estimate().valid) << "frame " << i;
    EXPECT_LT(e.estimate().water_weight, 0.05) << "frame " << i;
    EXPECT_LE(cv::norm(out, f.color, cv::NORM_INF), 1.0) << "frame " << i;
    EXPECT_GT(ssim(out, f.color), 0.999) << "frame " << i;
  }
}

// The same gate does not switch real water off: every family at type 7.
TEST(Enhancer, PhysicalRestoresEveryFamilyOnADegradedRealFrame) {
  const std::string dir = testing::shared_data_dir() + "/tum_fr1_rpy_150";
  SEAMESH_REQUIRE_DATA(dir + "/rgb.txt");
  const auto ds = open_dataset(dir);
  const RgbdFrame f = ds->load(1);
  for (const auto& model : water_model_names()) {
    WaterParams p = water_preset("7");
    p.model = water_model_from_name(model);
    p.range_scale = 2.0;
    PhysicalEnhancer e(with_method("physical"));
    const cv::Mat deg = degrade_image(f.color, f.depth_m, p, 3);
    const cv::Mat out = e.enhance(deg, f.depth_m);
    EXPECT_GT(e.estimate().water_weight, 0.95) << model;
    EXPECT_GT(psnr(out, f.color), psnr(deg, f.color) + 3.0) << model;
  }
}

TEST(Enhancer, OnnxRunsOnARealImageAndImprovesUieb) {
  SEAMESH_REQUIRE_DATA(dnnet_model());
  const std::string dir = testing::shared_data_dir() + "/underwater/uieb90";
  SEAMESH_REQUIRE_DATA(dir + "/raw");
  auto e = make_enhancer(with_method("onnx:" + dnnet_model()));
  std::vector<std::string> files;
  for (const auto& f : fs::directory_iterator(dir + "/raw")) files.push_back(f.path().filename().string());
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 5u);
  double gain = 0;
  for (int i = 0; i < 5; ++i) {
    cv::Mat raw = cv::imread(dir + "/raw/" + files[i]), ref = cv::imread(dir + "/reference/" + files[i]);
    ASSERT_FALSE(raw.empty());
    ASSERT_FALSE(ref.empty());
    cv::Mat out = e->enhance(raw, cv::Mat());
    ASSERT_EQ(out.size(), raw.size());
    gain += psnr(out, ref) - psnr(raw, ref);
  }
  EXPECT_GT(gain / 5, 1.0);
  // Odd sizes keep their geometry.
  cv::Mat odd = cv::imread(dir + "/raw/" + files[0])(cv::Rect(0, 0, 61, 37)).clone();
  EXPECT_EQ(e->enhance(odd, cv::Mat()).size(), odd.size());
}

}  // namespace
}  // namespace seamesh
