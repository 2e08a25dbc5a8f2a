#include "seamesh/water/degrade.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"
#include "seamesh/water/depth_fill.h"
#include "seamesh/water/psf_water.h"
#include "seamesh/water/spectral_water.h"
#include "seamesh/water/water_model.h"

namespace seamesh {
namespace {

cv::Mat texture(int w, int h, uint64_t seed) { return testing::random_texture(w, h, seed, 1.0); }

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


// ------------------------------------------------------------ model families

TEST(WaterModel, NamesRoundTripAndUnknownNameThrows) {
  ASSERT_EQ(water_model_names().size(), 4u);
  for (const auto& n : water_model_names()) EXPECT_EQ(water_model_name(water_model_from_name(n)), n);
  EXPECT_EQ(water_preset("5").model, WaterModel::kJaffe);  // the default family
  try {
    water_model_from_name("foo");
    FAIL() << "no throw";
  } catch (const Error& e) {
    std::string m = e.what();
    EXPECT_NE(m.find("'foo'"), std::string::npos) << m;
    EXPECT_NE(m.find("jaffe, revised, uwcnn, psf"), std::string::npos) << m;
  }
  WaterParams p = water_preset("5");
  p.model = static_cast<WaterModel>(7);
  EXPECT_THROW(p.check(), Error);
  p.model = WaterModel::kUwcnn;
  p.global_light = 1.5;
  EXPECT_THROW(p.check(), Error);
}

TEST(WaterModel, YamlRecordsTheModel) {
  const std::string dir = testing::make_temp_dir("water_yaml_model");
  WaterParams p = water_preset("7");
  p.model = WaterModel::kUwcnn;
  p.global_light = 0.85;
  write_water_yaml(dir + "/uwcnn.yaml", p);
  cv::FileStorage fu(dir + "/uwcnn.yaml", cv::FileStorage::READ);
  ASSERT_TRUE(fu.isOpened());
  EXPECT_EQ(static_cast<std::string>(fu["Water.model"]), "uwcnn");
  EXPECT_DOUBLE_EQ(static_cast<double>(fu["Water.global_light"]), 0.85);
  p.model = WaterModel::kRevised;
  write_water_yaml(dir + "/revised.yaml", p);
  cv::FileStorage fr(dir + "/revised.yaml", cv::FileStorage::READ);
  ASSERT_TRUE(fr.isOpened());
  EXPECT_EQ(static_cast<std::string>(fr["Water.model"]), "revised");
  EXPECT_NEAR(static_cast<double>(fr["Water.beta_B_per_m"][2]), spectral::backscatter_beta(p.beta)[2], 1e-8);
  EXPECT_TRUE(fr["Water.global_light"].empty());  // only uwcnn reads it
}

WaterParams quiet_model(const std::string& type, WaterModel m) {
  WaterParams p = quiet(type);
  p.model = m;
  return p;
}

// The veiling light each family tends to at infinite range, BGR in DN.
cv::Scalar veil_dn(const WaterParams& p) {
  const std::array<double, 3> v = veiling_light(p);
  return cv::Scalar(v[2] * 255, v[1] * 255, v[0] * 255);
}

class DegradeFamily : public ::testing::TestWithParam<WaterModel> {};

TEST_P(DegradeFamily, ZeroRangeGivesTheCleanImage) {
  cv::Mat img = texture(64, 48, 11);
  cv::Mat depth(img.size(), CV_32F, cv::Scalar(1e-7f));
  EXPECT_LE(max_abs_diff(degrade_image(img, depth, quiet_model("9", GetParam()), 0), img), 1.0);
}

TEST_P(DegradeFamily, LargeRangeGivesTheVeilingLight) {
  cv::Mat img = texture(64, 48, 12);
  cv::Mat depth(img.size(), CV_32F, cv::Scalar(500.f));
  for (const std::string type : {"I", "5", "9"}) {
    WaterParams p = quiet_model(type, GetParam());
    cv::Scalar v = veil_dn(p);
    cv::Mat veil(img.size(), CV_8UC3, cv::Scalar(v[0] + 0.5, v[1] + 0.5, v[2] + 0.5));
    EXPECT_LE(max_abs_diff(degrade_image(img, depth, p, 0), veil), 1.0) << type;
  }
}

TEST_P(DegradeFamily, MonotoneTowardsTheVeilAsRangeGrows) {
  cv::Mat img = texture(64, 48, 13);
  for (const std::string type : {"1", "7"}) {
    WaterParams p = quiet_model(type, GetParam());
    p.psf_sigma_px_per_m = 0;  // jaffe: isolate attenuation from blur
    cv::Mat veil(img.size(), CV_64FC3, veil_dn(p));
    double prev = 1e18;
    for (float z : {0.25f, 0.5f, 1.f, 2.f, 4.f, 8.f, 16.f}) {
      cv::Mat out;
      degrade_image(img, cv::Mat(img.size(), CV_32F, cv::Scalar(z)), p, 0).convertTo(out, CV_64FC3);
      const double d = cv::norm(out, veil, cv::NORM_L1);
      EXPECT_LT(d, prev) << type << " at " << z << " m";
      prev = d;
    }
  }
}

TEST_P(DegradeFamily, DeterministicUnderSeed) {
  cv::Mat img = texture(80, 60, 14);
  cv::Mat depth(img.size(), CV_32F, cv::Scalar(2.f));
  WaterParams p = water_preset("5");
  p.model = GetParam();
  cv::Mat a = degrade_image(img, depth, p, 42), b = degrade_image(img, depth, p, 42),
          c = degrade_image(img, depth, p, 43);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 0.0);
}

TEST_P(DegradeFamily, LightAndNoiseApply) {
  cv::Mat img(48, 64, CV_8UC3, cv::Scalar(200, 200, 200));
  cv::Mat depth(img.size(), CV_32F, cv::Scalar(3.f));
  WaterParams p = quiet_model("1", GetParam());
  cv::Mat unlit = degrade_image(img, depth, p, 0);
  p.light.enabled = true;
  EXPECT_GT(cv::norm(degrade_image(img, depth, p, 0), unlit, cv::NORM_INF), 0.0);
  WaterParams n = water_preset("1");
  n.model = GetParam();
  EXPECT_GT(cv::norm(degrade_image(img, depth, n, 0), unlit, cv::NORM_INF), 0.0);
}

INSTANTIATE_TEST_SUITE_P(Families, DegradeFamily,
                         ::testing::Values(WaterModel::kJaffe, WaterModel::kRevised, WaterModel::kUwcnn,
                                           WaterModel::kPsf),
                         [](const ::testing::TestParamInfo<WaterModel>& i) { return water_model_name(i.param); });

TEST(DegradeUwcnn, MatchesTheClosedForm) {
  cv::Mat img = texture(32, 24, 15);
  cv::Mat depth(img.size(), CV_32F);
  for (int y = 0; y < depth.rows; ++y)
    for (int x = 0; x < depth.cols; ++x) depth.at<float>(y, x) = 0.2f + 0.3f * x + 0.1f * y;
  WaterParams p = quiet_model("7", WaterModel::kUwcnn);
  p.global_light = 0.8;
  p.range_scale = 1.5;
  cv::Mat out = degrade_image(img, depth, p, 0);
  const double nrer[3] = {0.62, 0.61, 0.50};  // type 7, RGB (the UWCNN table)
  for (const cv::Point& q : {cv::Point(0, 0), cv::Point(5, 3), cv::Point(17, 11), cv::Point(31, 23)}) {
    const double z = depth.at<float>(q) * 1.5;
    for (int c = 0; c < 3; ++c) {  // c: RGB
      const double J = img.at<cv::Vec3b>(q)[2 - c] / 255.0, T = std::pow(nrer[c], z);
      const double I = J * T + 0.8 * (1 - T);
      EXPECT_NEAR(out.at<cv::Vec3b>(q)[2 - c], I * 255, 0.5 + 1e-3) << q << " channel " << c;
    }
  }
}

// Effective wideband coefficient of the direct signal, -ln(D_c / J_c) / z.
std::array<double, 3> revised_beta_D(const std::array<double, 3>& beta, const Eigen::Vector3d& J_rgb, double z) {
  const Eigen::Vector3d D = spectral::direct_matrix(beta, z) * J_rgb;
  return {-std::log(D[0] / J_rgb[0]) / z, -std::log(D[1] / J_rgb[1]) / z, -std::log(D[2] / J_rgb[2]) / z};
}

TEST(DegradeRevised, DirectAttenuationDependsOnReflectanceAndRange) {
  // Coastal type 9, blue channel: the band values change most between the
  // blue and green centres there, so the wideband effect is clearest.
  const std::array<double, 3> beta = water_preset("9").beta;
  const Eigen::Vector3d blue(0.1, 0.2, 0.8), grey(0.5, 0.5, 0.5);
  const std::array<double, 3> b3 = revised_beta_D(beta, blue, 3.0), g3 = revised_beta_D(beta, grey, 3.0),
                              g1 = revised_beta_D(beta, grey, 1.0), g8 = revised_beta_D(beta, grey, 8.0);
  // Same water, same range, same channel: a blue and a grey surface lose
  // their blue at different rates (beta_D depends on the reflectance).
  EXPECT_GT(std::abs(b3[2] - g3[2]), 0.02 * g3[2]) << b3[2] << " vs " << g3[2];
  const std::array<double, 3> bB = spectral::backscatter_beta(beta);
  // beta_B differs from the direct attenuation.
  EXPECT_GT(std::abs(bB[2] - g3[2]), 0.02 * bB[2]) << bB[2] << " vs " << g3[2];
  for (int c = 0; c < 3; ++c) {
    EXPECT_GT(g1[c], g8[c]) << "beta_D falls with range, channel " << c;
    EXPECT_NE(bB[c], g3[c]) << "channel " << c;
  }
  // The identity at zero range, and the tabulated matrices follow the exact ones.
  EXPECT_LT((spectral::direct_matrix(beta, 0.0) - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  const RevisedDirectLut lut(beta, 6.0);
  for (double z : {0.0, 0.013, 2.345, 6.0})
    EXPECT_LT((lut.at(z).cast<double>() - spectral::direct_matrix(beta, z)).norm(), 1e-4) << z;
}

TEST(DegradeRevised, ImageFollowsTheSpectralDirectSignal) {
  const cv::Mat img(24, 32, CV_8UC3, cv::Scalar(25, 25, 204));  // BGR: a red surface
  WaterParams p = quiet_model("7", WaterModel::kRevised);
  for (auto& b : p.B_inf) b = 0;  // only the direct signal
  cv::Mat out = degrade_image(img, cv::Mat(img.size(), CV_32F, cv::Scalar(3.f)), p, 0);
  const Eigen::Vector3d D =
      (spectral::direct_matrix(p.beta, 3.0) * Eigen::Vector3d(204, 25, 25) / 255.0).cwiseMax(0.0) * 255.0;
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(out.at<cv::Vec3b>(5, 7)[2 - c], D[c], 0.5 + 1e-3) << "channel " << c;
}

TEST(DegradeRevised, SpectrumFollowsTheBandValues) {
  const std::array<double, 3> beta = {0.5, 0.2, 0.1};
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(spectral::attenuation_per_m(beta, spectral::kBandCentreNm[c]), beta[c], 1e-12);
  EXPECT_DOUBLE_EQ(spectral::attenuation_per_m(beta, 400), 0.1);  // constant beyond the ends
  EXPECT_DOUBLE_EQ(spectral::attenuation_per_m(beta, 700), 0.5);
  // Log-linear: the geometric mean half-way between G and R.
  EXPECT_NEAR(spectral::attenuation_per_m(beta, 587.5), std::sqrt(0.5 * 0.2), 1e-12);
  EXPECT_EQ(spectral::wavelengths_nm().size(), 31u);
}

}  // namespace
}  // namespace seamesh

namespace seamesh {
namespace {

// psf: a flat surface is not changed by a unit-sum PSF, so it follows the
// closed form J t + V (1 - t) exactly, with the family's own veil.
TEST(DegradePsf, FlatSurfaceFollowsTheClosedForm) {
  cv::Mat img(40, 50, CV_8UC3, cv::Scalar(60, 140, 220));
  WaterParams p = quiet_model("7", WaterModel::kPsf);
  p.range_scale = 2.0;
  const std::array<double, 3> V = veiling_light(p);
  for (float d : {0.5f, 1.5f, 3.f}) {
    cv::Mat out = degrade_image(img, cv::Mat(img.size(), CV_32F, cv::Scalar(d)), p, 0);
    for (int c = 0; c < 3; ++c) {  // RGB
      const double t = std::exp(-p.beta[c] * d * 2.0), J = img.at<cv::Vec3b>(20, 25)[2 - c] / 255.0;
      EXPECT_NEAR(out.at<cv::Vec3b>(20, 25)[2 - c], 255 * (J * t + V[c] * (1 - t)), 0.5 + 1e-3) << d << " m, " << c;
    }
  }
}

// The veil is the family's own: jaffe's B_inf table does not reach it, and
// the derived colour follows scatter_albedo exp(-beta ambient_depth_m).
TEST(DegradePsf, VeilIsItsOwn) {
  WaterParams p = quiet_model("5", WaterModel::kPsf);
  const std::array<double, 3> V = veiling_light(p);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(V[c], p.scatter_albedo[c] * std::exp(-p.beta[c] * p.ambient_depth_m), 1e-12);
  cv::Mat img = texture(48, 36, 21);
  cv::Mat depth(img.size(), CV_32F, cv::Scalar(2.f));
  cv::Mat a = degrade_image(img, depth, p, 0);
  p.B_inf = {0.9, 0.9, 0.9};
  p.G = 0;
  EXPECT_EQ(cv::norm(a, degrade_image(img, depth, p, 0), cv::NORM_INF), 0.0);
  p.veil = {0.6, 0.7, 0.5};
  EXPECT_EQ(veiling_light(p)[1], 0.7);
  EXPECT_GT(cv::norm(a, degrade_image(img, depth, p, 0), cv::NORM_INF), 10.0);
  p.veil = {0.6, 1.7, 0.5};
  EXPECT_THROW(p.check(), Error);
}

// The blur: sigma grows as sqrt(range), and the texture's contrast falls
// faster than the attenuation alone (no gain: the mean follows t).
TEST(DegradePsf, BlurGrowsWithRangeWithoutGain) {
  WaterParams p = quiet_model("9", WaterModel::kPsf);
  p.psf_angle_rad = 0.02;
  EXPECT_NEAR(psf_sigma_px(p, 1, 4.0, 500) / psf_sigma_px(p, 1, 1.0, 500), 2.0, 1e-9);
  EXPECT_EQ(psf_sigma_px(p, 1, 0.0, 500), 0.0);
  cv::Mat img = texture(96, 72, 22);
  cv::Mat grey;
  double prev_ratio = 1e9;
  for (float z : {0.5f, 2.f, 4.f}) {
    cv::Mat out = degrade_image(img, cv::Mat(img.size(), CV_32F, cv::Scalar(z)), p, 0);
    std::vector<cv::Mat> po, pi;
    cv::split(out, po);
    cv::split(img, pi);
    // Green plane: detail (std dev) over attenuation, against the clean one.
    cv::Scalar mo, so, mi, si;
    cv::meanStdDev(po[1], mo, so);
    cv::meanStdDev(pi[1], mi, si);
    const double t = std::exp(-p.beta[1] * z), V = veiling_light(p)[1] * 255;
    EXPECT_NEAR(mo[0], mi[0] * t + V * (1 - t), 1.0) << z;  // energy kept
    const double ratio = so[0] / (si[0] * t);
    EXPECT_LT(ratio, prev_ratio) << z;
    prev_ratio = ratio;
  }
  EXPECT_LT(prev_ratio, 0.8);
}

}  // namespace
}  // namespace seamesh
