#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "seamesh/core/error.h"
#include "seamesh/core/settings.h"
#include "seamesh/core/testing.h"
#include "seamesh/stereo/guided_upsample.h"
#include "seamesh/stereo/rectification.h"
#include "seamesh/stereo/block_subpixel.h"
#include "seamesh/stereo/stereo_depth.h"

namespace seamesh {
namespace {

// The right view of `left` for a per-pixel disparity map (left x maps to
// right x - d): right(x, y) = left(x + d, y), with d looked up at the right
// pixel (exact for disparity constant along rows).
cv::Mat right_view(const cv::Mat& left, const cv::Mat& disp_at_right) {
  cv::Mat mx(left.size(), CV_32F), my(left.size(), CV_32F);
  for (int y = 0; y < left.rows; ++y)
    for (int x = 0; x < left.cols; ++x) {
      mx.at<float>(y, x) = x + disp_at_right.at<float>(y, x);
      my.at<float>(y, x) = (float)y;
    }
  cv::Mat right;
  cv::remap(left, right, mx, my, cv::INTER_CUBIC, cv::BORDER_REFLECT);
  return right;
}

struct ErrorStats {
  double valid = 0;       // share of the region with a disparity
  double median_abs = 0;  // px, over the valid ones
  double bad_1px = 0;     // share of the valid ones off by more than 1 px
};

ErrorStats compare(const cv::Mat& est, const cv::Mat& truth, const cv::Rect& region) {
  std::vector<double> err;
  size_t n = 0, bad = 0;
  for (int y = region.y; y < region.br().y; ++y)
    for (int x = region.x; x < region.br().x; ++x) {
      ++n;
      const float e = est.at<float>(y, x);
      if (std::isnan(e)) continue;
      const double d = std::abs(e - truth.at<float>(y, x));
      err.push_back(d);
      if (d > 1.0) ++bad;
    }
  ErrorStats s;
  s.valid = n ? (double)err.size() / n : 0;
  if (!err.empty()) {
    std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
    s.median_abs = err[err.size() / 2];
    s.bad_1px = (double)bad / err.size();
  }
  return s;
}

StereoOptions options(int downscale) {
  StereoOptions o;
  o.downscale = downscale;
  o.max_depth_m = 1e6;
  return o;
}

const cv::Rect kInterior(80, 20, 640 - 100, 480 - 40);  // away from the left band SGBM cannot match

TEST(StereoDepth, RecoversAConstantSubpixelDisparity) {
  const cv::Mat left = testing::random_texture(640, 480, 3, 1.2);
  const cv::Mat truth(left.size(), CV_32F, cv::Scalar(9.37f));
  const cv::Mat right = right_view(left, truth);
  for (int s : {1, 2}) {
    StereoOptions o = options(s);
    o.refine_iterations = 2;
    StereoDepth sd(o, 50.0);
    const StereoDepthResult r = sd.compute(left, right);
    const ErrorStats e = compare(r.disparity_px, truth, kInterior);
    SCOPED_TRACE(s);
    EXPECT_GT(e.valid, 0.95);
    EXPECT_LT(e.median_abs, 0.1);  // subpixel: whole pixels would be 0.37 off
    EXPECT_LT(e.bad_1px, 0.01);
    // SGBM's own parabola fit alone is subpixel too, if biased towards whole pixels.
    StereoDepth plain(options(s), 50.0);
    EXPECT_LT(compare(plain.compute(left, right).disparity_px, truth, kInterior).median_abs, s == 1 ? 0.25 : 0.55);
    // depth = bf / disparity
    EXPECT_NEAR(r.depth_m.at<float>(240, 320), 50.0 / r.disparity_px.at<float>(240, 320), 1e-4);
  }
}

TEST(StereoDepth, FollowsASlantedPlane) {
  // Disparity growing down the image, as a seabed seen forward-down does.
  const cv::Mat left = testing::random_texture(640, 480, 5, 1.2);
  cv::Mat truth(left.size(), CV_32F);
  for (int y = 0; y < truth.rows; ++y) truth.row(y).setTo(6.0 + 30.0 * y / truth.rows);
  const cv::Mat right = right_view(left, truth);
  for (int s : {1, 2}) {
    StereoDepth sd(options(s), 50.0);
    const ErrorStats e = compare(sd.compute(left, right).disparity_px, truth, kInterior);
    SCOPED_TRACE(s);
    EXPECT_GT(e.valid, 0.9);
    EXPECT_LT(e.median_abs, 0.3);
    EXPECT_LT(e.bad_1px, 0.02);
  }
}

TEST(StereoDepth, InvalidatesFlatAndOccludedPixelsInsteadOfGuessing) {
  // A textured background at disparity 8 with a nearer textured square at 24
  // and a flat grey band that nothing can be matched on.
  cv::Mat left = testing::random_texture(640, 480, 7, 1.2);
  const cv::Mat fg = testing::random_texture(640, 480, 8, 1.2);
  const cv::Rect square(300, 150, 160, 160), flat(100, 380, 400, 60);
  cv::Mat truth(left.size(), CV_32F, cv::Scalar(8.0f));
  // Right image: background shifted by 8, the square by 24 on top of it.
  cv::Mat right = right_view(left, truth);
  const cv::Rect square_right(square.x - 24, square.y, square.width, square.height);
  fg(square).copyTo(right(square_right));
  fg(square).copyTo(left(square));
  truth(square).setTo(24.0f);
  left(flat).setTo(cv::Scalar(90, 90, 90));
  right(cv::Rect(flat.x - 8, flat.y, flat.width, flat.height)).setTo(cv::Scalar(90, 90, 90));
  for (int s : {1, 2}) {
    StereoDepth sd(options(s), 50.0);
    const cv::Mat d = sd.compute(left, right).disparity_px;
    SCOPED_TRACE(s);
    // The flat band (shrunk by a block) has no depth.
    EXPECT_LT(compare(d, truth, cv::Rect(flat.x + 10, flat.y + 10, flat.width - 20, flat.height - 20)).valid, 0.05);
    // The band left of the square is seen by the left camera only: its
    // pixels are dropped or get the background's disparity, not a guess.
    const cv::Rect occluded(square.x - 14, square.y + 10, 10, square.height - 20);
    const ErrorStats occ = compare(d, truth, occluded);
    EXPECT_LT(occ.valid * occ.bad_1px, 0.2);
    // Everywhere else what has depth is right.
    const ErrorStats all = compare(d, truth, kInterior);
    EXPECT_LT(all.bad_1px, 0.03);
    EXPECT_LT(compare(d, truth, cv::Rect(square.x + 8, square.y + 8, 144, 144)).median_abs, 0.3);
  }
}

TEST(StereoDepth, ChecksItsInput) {
  StereoDepth sd(options(2), 50.0);
  EXPECT_THROW(sd.compute(cv::Mat(480, 640, CV_8UC3), cv::Mat(480, 320, CV_8UC3)), Error);
  EXPECT_THROW(sd.compute(cv::Mat(481, 640, CV_8UC3), cv::Mat(481, 640, CV_8UC3)), Error);  // odd size, downscale 2
  EXPECT_THROW(StereoDepth(options(2), 0.0), SettingsError);
  StereoOptions o = options(2);
  o.block_size = 4;
  EXPECT_THROW(o.check(), SettingsError);
  o = options(2);
  o.num_disparities = 48;  // not a multiple of 32
  EXPECT_THROW(o.check(), SettingsError);
}

TEST(DisparityToDepth, InvertsAndCutsTheRange) {
  cv::Mat d = (cv::Mat_<float>(1, 5) << 10.0f, 2.0f, 0.0f, -1.0f, std::nanf(""));
  const cv::Mat z = disparity_to_depth(d, 40.0, 10.0);
  EXPECT_FLOAT_EQ(z.at<float>(0, 0), 4.0f);
  EXPECT_TRUE(std::isnan(z.at<float>(0, 1)));  // 20 m > max
  EXPECT_TRUE(std::isnan(z.at<float>(0, 2)));
  EXPECT_TRUE(std::isnan(z.at<float>(0, 3)));
  EXPECT_TRUE(std::isnan(z.at<float>(0, 4)));
}

TEST(GuidedUpsample, InterpolatesSurfacesAndSnapsEdgesToTheImage) {
  // Coarse 8x4: a ramp on the left half, a step from 10 to 30 on the right.
  // The fine guide's edge falls at fine column 25, inside coarse column 12.
  const int f = 2;
  cv::Mat dc(4, 16, CV_32F), gc(4, 16, CV_8U), gf(8, 32, CV_8U);
  for (int j = 0; j < 16; ++j) {
    dc.col(j).setTo(j < 8 ? 5.0f + 0.2f * j : (j <= 12 ? 10.0f : 30.0f));
    gc.col(j).setTo(j <= 12 ? 50 : 200);
  }
  for (int x = 0; x < 32; ++x) gf.col(x).setTo(x <= 25 ? 50 : 200);
  GuidedUpsampleOptions o;
  o.factor = f;
  const cv::Mat d = upsample_disparity_guided(dc, gc, gf, o);
  ASSERT_EQ(d.size(), gf.size());
  // Ramp: bilinear between coarse samples (fine x = 7 lies between coarse 3 and 4).
  EXPECT_NEAR(d.at<float>(3, 7), 5.0f + 0.2f * 3.25f, 1e-5);
  // Edge: each fine pixel takes the side of the image it belongs to, no blend.
  for (int x = 20; x < 32; ++x) EXPECT_FLOAT_EQ(d.at<float>(3, x), x <= 25 ? 10.0f : 30.0f) << x;
  // A pixel unlike every neighbour gets none.
  cv::Mat gf2 = gf.clone();
  gf2.at<uchar>(3, 26) = 125;
  EXPECT_TRUE(std::isnan(upsample_disparity_guided(dc, gc, gf2, o).at<float>(3, 26)));
}

TEST(EquiangularOffset, FindsTheMinimumOfAVExactly) {
  for (double t : {-0.95, -0.6, -0.5, -0.2, 0.0, 0.13, 0.5, 0.77, 1.0}) {
    const double s = 3.5, a = 10.0;
    const auto off = equiangular_offset(a + s * std::abs(-1 - t), a + s * std::abs(t), a + s * std::abs(1 - t));
    ASSERT_TRUE(off.has_value()) << t;
    EXPECT_NEAR(*off, t, 1e-12);
  }
  EXPECT_FALSE(equiangular_offset(5, 5, 5).has_value());  // flat
  EXPECT_FALSE(equiangular_offset(4, 6, 5).has_value());  // a peak, not a valley
  EXPECT_FALSE(equiangular_offset(0, 8, 9).has_value());  // the minimum lies beyond d - 1
}

TEST(ParabolaOffset, FindsTheVertexOfAParabolaExactly) {
  for (double t : {-1.0, -0.6, -0.2, 0.0, 0.37, 0.5, 0.9}) {
    const auto c = [t](double x) { return 7.0 + 2.5 * (x - t) * (x - t); };
    const auto off = parabola_offset(c(-1), c(0), c(1));
    ASSERT_TRUE(off.has_value()) << t;
    EXPECT_NEAR(*off, t, 1e-12);
  }
  EXPECT_FALSE(parabola_offset(5, 5, 5).has_value());  // flat
  EXPECT_FALSE(parabola_offset(4, 6, 5).has_value());  // opens downwards
  EXPECT_FALSE(parabola_offset(1, 8, 20).has_value()); // the vertex lies beyond d - 1
}

// A grey pair with noise of sigma 2 on both views, the right view of `truth`.
void noisy_grey_pair(const cv::Mat& texture, const cv::Mat& truth, uint64_t seed, cv::Mat* left, cv::Mat* right) {
  cv::Mat l, r;
  cv::cvtColor(texture, l, cv::COLOR_BGR2GRAY);
  r = right_view(l, truth);
  cv::RNG rng(seed);
  for (cv::Mat* m : {&l, &r}) {
    cv::Mat n(l.size(), CV_16S), m16;
    rng.fill(n, cv::RNG::NORMAL, 0, 2.0);
    m->convertTo(m16, CV_16S);
    m16 += n;
    m16.convertTo(*m, CV_8U);
  }
  *left = l;
  *right = r;
}

TEST(BlockSubpixel, RemovesSgbmsBiasTowardsWholePixelsOnASlantedPlane) {
  // A seabed seen forward-down: every fraction of a pixel occurs along the columns of disparity.
  cv::Mat truth(480, 640, CV_32F);
  for (int y = 0; y < truth.rows; ++y) truth.row(y).setTo(6.0 + 30.0 * y / truth.rows);
  cv::Mat left, right;
  noisy_grey_pair(testing::random_texture(640, 480, 11, 1.5), truth, 12, &left, &right);
  StereoOptions o = options(2);
  o.subpixel = "sgbm";
  StereoDepth plain(o, 50.0);
  const ErrorStats e0 = compare(plain.compute(left, right).disparity_px, truth, kInterior);
  EXPECT_GT(e0.median_abs, 0.15);  // SGBM's parabola at half resolution
  for (const char* cost : {"ssd", "sad"}) {
    o.subpixel = cost;
    StereoDepth refined(o, 50.0);
    const ErrorStats e1 = compare(refined.compute(left, right).disparity_px, truth, kInterior);
    SCOPED_TRACE(cost);
    EXPECT_LT(e1.median_abs, 0.4 * e0.median_abs);
    EXPECT_GE(e1.valid, e0.valid - 1e-9);  // no confidence test: nothing is dropped
    EXPECT_LE(e1.bad_1px, e0.bad_1px + 0.002);
  }
}

TEST(BlockSubpixel, RecoversTheTruthFromAnInputUpToAPixelOff) {
  cv::Mat truth(480, 640, CV_32F);
  for (int y = 0; y < truth.rows; ++y) truth.row(y).setTo(12.0 + 0.01 * y);
  cv::Mat left, right;
  noisy_grey_pair(testing::random_texture(640, 480, 13, 1.5), truth, 14, &left, &right);
  for (float off : {-1.2f, -0.8f, -0.49f, 0.25f, 0.49f, 0.8f, 1.2f}) {
    BlockSubpixelOptions so;
    so.smooth_sigma_px = 0;  // the fit alone
    so.max_change_px = 2.0;
    const ErrorStats e = compare(refine_disparity_block(left, right, truth + off, so), truth, kInterior);
    SCOPED_TRACE(off);
    EXPECT_GT(e.valid, 0.99);
    EXPECT_LT(e.median_abs, 0.06);
    // A change beyond max_change_px keeps the input.
    so.max_change_px = 1.0;
    const ErrorStats kept = compare(refine_disparity_block(left, right, truth + off, so), truth, kInterior);
    if (std::abs(off) > 1.1f) EXPECT_NEAR(kept.median_abs, std::abs(off), 1e-4);
    else EXPECT_LT(kept.median_abs, 0.06);
  }
  // NaN in, NaN out; a window that leaves the image keeps the input.
  cv::Mat in = truth + 0.3f;
  in.at<float>(200, 300) = std::nanf("");
  const cv::Mat d = refine_disparity_block(left, right, in, BlockSubpixelOptions());
  EXPECT_TRUE(std::isnan(d.at<float>(200, 300)));
  EXPECT_FLOAT_EQ(d.at<float>(0, 300), in.at<float>(0, 300));
  EXPECT_FLOAT_EQ(d.at<float>(200, 5), in.at<float>(200, 5));  // x - d - window < 0
}

TEST(BlockSubpixel, DropsAFlatCostCurveOnlyWhenAskedTo) {
  const cv::Mat truth(480, 640, CV_32F, cv::Scalar(10.3f));
  cv::Mat left, right;
  noisy_grey_pair(testing::random_texture(640, 480, 15, 1.5), truth, 16, &left, &right);
  const cv::Rect flat(200, 150, 200, 100);
  left(flat).setTo(100);
  right(flat - cv::Point(10, 0)).setTo(100);
  const cv::Rect inner(flat.x + 10, flat.y + 10, flat.width - 20, flat.height - 20);
  BlockSubpixelOptions so;
  EXPECT_GT(compare(refine_disparity_block(left, right, truth, so), truth, inner).valid, 0.99);
  so.min_slope = 1.0;
  const cv::Mat d = refine_disparity_block(left, right, truth, so);
  EXPECT_LT(compare(d, truth, inner).valid, 0.01);
  EXPECT_GT(compare(d, truth, cv::Rect(80, 300, 500, 150)).valid, 0.99);  // textured: kept
}

TEST(BlockSubpixel, ChecksItsInput) {
  const cv::Mat g(48, 64, CV_8U, cv::Scalar(0)), d(48, 64, CV_32F, cv::Scalar(1));
  EXPECT_THROW(refine_disparity_block(g, g, cv::Mat(48, 63, CV_32F), BlockSubpixelOptions()), Error);
  EXPECT_THROW(refine_disparity_block(cv::Mat(48, 64, CV_8UC3), g, d, BlockSubpixelOptions()), Error);
  BlockSubpixelOptions even;
  even.window = 8;
  EXPECT_THROW(refine_disparity_block(g, g, d, even), Error);
  StereoOptions o = options(2);
  o.subpixel_window = 8;
  EXPECT_THROW(o.check(), SettingsError);
}

std::string euroc_yaml() { return std::string(SEAMESH_TEST_DATA_DIR) + "/orbslam2_EuRoC.yaml"; }

TEST(StereoCalibration, ReadsOrbSlam2StereoSettingsUnchanged) {
  const Settings s = Settings::load(euroc_yaml());
  const auto c = read_orbslam_stereo_calibration(s);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->size, cv::Size(752, 480));
  EXPECT_NEAR(c->bf(), 47.90639384423901, 1e-9);
  EXPECT_NEAR(c->rectified_camera().fx(), 435.2046959714599, 1e-9);
  EXPECT_NEAR(c->left.K.at<double>(1, 2), 248.375, 1e-12);
  EXPECT_NEAR(c->right.D.at<double>(0, 0), -0.28368365, 1e-12);
  EXPECT_EQ(c->left.D.cols, 5);
  // A file without LEFT.K is a rectified pair; a wrong shape names the key.
  EXPECT_FALSE(read_orbslam_stereo_calibration(Settings::from_string("Camera.bf: 40\n")));
  try {
    read_orbslam_stereo_calibration(Settings::from_string(
        "LEFT.width: 4\nLEFT.height: 4\nRIGHT.width: 4\nRIGHT.height: 4\n"
        "LEFT.K: !!opencv-matrix\n   rows: 2\n   cols: 2\n   dt: d\n   data: [1, 0, 0, 1]\n",
        "bad.yaml"));
    ADD_FAILURE();
  } catch (const SettingsError& e) {
    EXPECT_NE(std::string(e.what()).find("LEFT.K"), std::string::npos) << e.what();
  }
}

// Projects points seen by the raw left camera into both raw images, with the
// right camera placed as the calibration says (rectified frames differ by the
// baseline along x).
void project_raw(const StereoCalibration& c, const std::vector<cv::Point3d>& X_left, std::vector<cv::Point2d>* pl,
                 std::vector<cv::Point2d>* pr) {
  const double b = c.bf() / c.right.P.at<double>(0, 0);
  std::vector<cv::Point3d> X_right;
  for (const auto& X : X_left) {
    cv::Mat x = c.left.R * cv::Mat(cv::Vec3d(X.x, X.y, X.z));  // rectified left
    x.at<double>(0) -= b;                                       // rectified right
    cv::Mat xr = c.right.R.t() * x;                             // raw right
    X_right.emplace_back(xr.at<double>(0), xr.at<double>(1), xr.at<double>(2));
  }
  const cv::Mat zero = cv::Mat::zeros(3, 1, CV_64F);
  cv::projectPoints(X_left, zero, zero, c.left.K, c.left.D, *pl);
  cv::projectPoints(X_right, zero, zero, c.right.K, c.right.D, *pr);
}

TEST(StereoRectifier, AlignsRowsAndGivesDisparityBfOverDepth) {
  const auto c = read_orbslam_stereo_calibration(Settings::load(euroc_yaml()));
  ASSERT_TRUE(c);
  const StereoRectifier rect(*c);
  // One bright dot per image where a point 3 m away projects; after
  // rectification both dots lie on one row, bf / Z apart.
  const cv::Point3d X(0.2, -0.1, 3.0);
  std::vector<cv::Point2d> pl, pr;
  project_raw(*c, {X}, &pl, &pr);
  cv::Mat L(c->size, CV_8UC1, cv::Scalar(0)), R(c->size, CV_8UC1, cv::Scalar(0));
  cv::circle(L, cv::Point(cvRound(pl[0].x * 16), cvRound(pl[0].y * 16)), 3 * 16, cv::Scalar(255), -1, cv::LINE_AA, 4);
  cv::circle(R, cv::Point(cvRound(pr[0].x * 16), cvRound(pr[0].y * 16)), 3 * 16, cv::Scalar(255), -1, cv::LINE_AA, 4);
  cv::Mat Lr, Rr;
  rect.rectify(L, R, &Lr, &Rr);
  const cv::Moments ml = cv::moments(Lr), mr = cv::moments(Rr);
  const cv::Point2d cl(ml.m10 / ml.m00, ml.m01 / ml.m00), cr(mr.m10 / mr.m00, mr.m01 / mr.m00);
  const cv::Mat Xr = c->left.R * cv::Mat(cv::Vec3d(X.x, X.y, X.z));
  const double z = Xr.at<double>(2);
  EXPECT_NEAR(cl.y, cr.y, 0.3);
  EXPECT_NEAR(cl.x - cr.x, c->bf() / z, 0.3);
  EXPECT_NEAR(cl.x, c->left.P.at<double>(0, 0) * Xr.at<double>(0) / z + c->left.P.at<double>(0, 2), 0.5);
  EXPECT_THROW(rect.rectify(cv::Mat(10, 10, CV_8UC1), cv::Mat(10, 10, CV_8UC1), &Lr, &Rr), Error);
}

// A raw image of one camera of `c` that, once rectified, is `rectified`:
// each raw pixel samples the rectified image where rectification sends it.
cv::Mat unrectify(const cv::Mat& rectified, const StereoCameraCalibration& cam, cv::Size size) {
  std::vector<cv::Point2f> raw, rect;
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) raw.emplace_back((float)x, (float)y);
  cv::undistortPoints(raw, rect, cam.K, cam.D, cam.R, cam.P);
  cv::Mat mx(size, CV_32F), my(size, CV_32F);
  for (size_t i = 0; i < rect.size(); ++i) {
    mx.at<float>((int)raw[i].y, (int)raw[i].x) = rect[i].x;
    my.at<float>((int)raw[i].y, (int)raw[i].x) = rect[i].y;
  }
  cv::Mat out;
  cv::remap(rectified, out, mx, my, cv::INTER_CUBIC, cv::BORDER_REFLECT);
  return out;
}

TEST(StereoDepth, RawPairThroughOrbSlam2RectificationGivesTheRectifiedDisparity) {
  // A rectified pair with a known slanted disparity, turned into the raw
  // (distorted, unrectified) images of ORB-SLAM2's EuRoC cameras: the stage
  // rectifies them back and must find that disparity.
  const auto c = read_orbslam_stereo_calibration(Settings::load(euroc_yaml()));
  ASSERT_TRUE(c);
  const cv::Mat rect_left = testing::random_texture(c->size.width, c->size.height, 11, 1.2);
  cv::Mat truth(rect_left.size(), CV_32F);
  for (int y = 0; y < truth.rows; ++y) truth.row(y).setTo(8.0 + 16.0 * y / truth.rows);
  const cv::Mat rect_right = right_view(rect_left, truth);
  const cv::Mat raw_left = unrectify(rect_left, c->left, c->size), raw_right = unrectify(rect_right, c->right, c->size);
  StereoDepth sd(options(2), c->bf(), *c);
  const cv::Mat raw_left_copy = raw_left.clone();
  const StereoDepthResult r = sd.compute(raw_left, raw_right);
  ASSERT_EQ(r.left_rect.size(), c->size);
  EXPECT_EQ(cv::norm(raw_left, raw_left_copy, cv::NORM_INF), 0.0);  // the input is left as it was
  const ErrorStats e = compare(r.disparity_px, truth, cv::Rect(120, 40, c->size.width - 200, c->size.height - 80));
  EXPECT_GT(e.valid, 0.85);
  EXPECT_LT(e.median_abs, 0.4);
  EXPECT_LT(e.bad_1px, 0.03);
  // Without the calibration the raw pair is not row-aligned and matches far worse.
  StereoDepth unrectified(options(2), c->bf());
  const ErrorStats bad = compare(unrectified.compute(raw_left, raw_right).disparity_px, truth,
                                 cv::Rect(120, 40, c->size.width - 200, c->size.height - 80));
  EXPECT_GT(bad.median_abs, 2 * e.median_abs);
}

TEST(StereoCalibration, ReadsOpenCvStereoCalibrationAndRectifiesIt) {
  const std::string dir = testing::make_temp_dir("stereo_calib");
  const std::string path = dir + "/stereo.yaml";
  const cv::Mat K = (cv::Mat_<double>(3, 3) << 500, 0, 320, 0, 500, 240, 0, 0, 1);
  const cv::Mat D = (cv::Mat_<double>(1, 5) << -0.1, 0.01, 0, 0, 0);
  cv::Mat R;
  cv::Rodrigues(cv::Vec3d(0.01, -0.02, 0.005), R);
  const cv::Mat T = (cv::Mat_<double>(3, 1) << -0.12, 0.002, 0.001);  // right camera 12 cm to the right
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "M1" << K << "D1" << D << "M2" << K << "D2" << D << "R" << R << "T" << T;
  }
  const StereoCalibration c = read_opencv_stereo_calibration(path, cv::Size(640, 480));
  EXPECT_NEAR(c.bf(), c.right.P.at<double>(0, 0) * cv::norm(T), 1e-6);
  // A point projects to one row of both rectified images.
  std::vector<cv::Point2d> pl, pr;
  project_raw(c, {cv::Point3d(0.3, 0.2, 2.5)}, &pl, &pr);
  std::vector<cv::Point2d> ul, ur;
  cv::undistortPoints(pl, ul, c.left.K, c.left.D, c.left.R, c.left.P);
  cv::undistortPoints(pr, ur, c.right.K, c.right.D, c.right.R, c.right.P);
  EXPECT_NEAR(ul[0].y, ur[0].y, 1e-6);
  EXPECT_THROW(read_opencv_stereo_calibration(dir + "/missing.yaml", cv::Size(640, 480)), IoError);
  {
    cv::FileStorage fs(dir + "/partial.yaml", cv::FileStorage::WRITE);
    fs << "M1" << K << "D1" << D;
  }
  try {
    read_opencv_stereo_calibration(dir + "/partial.yaml", cv::Size(640, 480));
    ADD_FAILURE();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("K2"), std::string::npos) << e.what();
  }
}

// EuRoC's sensor.yaml pair: a point placed with the cameras' own body poses
// (not the calibration's result) lands on one row of both rectified images,
// bf / Z apart, so the relative pose was taken the right way round.
TEST(StereoCalibration, ReadsEurocSensorYamlAndRectifiesIt) {
  const std::string root = testing::make_temp_dir("euroc_calib");
  cv::Matx33d Rb0, Rrel;
  cv::Rodrigues(cv::Vec3d(0.1, -1.5, 0.05), Rb0);  // cam0 in the body frame
  cv::Rodrigues(cv::Vec3d(0.004, -0.01, 0.002), Rrel);  // cam1's axes in cam0's
  const cv::Vec3d t0(0.05, -0.02, 0.1), b_cam0(0.11, 0.001, -0.002);  // cam1's centre in cam0
  const cv::Matx33d Rb1 = Rb0 * Rrel;
  const cv::Vec3d t1 = t0 + Rb0 * b_cam0;
  auto write = [&](const std::string& cam, const cv::Matx33d& R, const cv::Vec3d& t, const std::string& extra) {
    std::filesystem::create_directories(root + "/" + cam);
    std::ofstream f(root + "/" + cam + "/sensor.yaml");
    f << "%YAML:1.0\nsensor_type: camera\ncomment: test\nT_BS:\n  cols: 4\n  rows: 4\n  data: [";
    f.precision(15);
    for (int r = 0; r < 3; ++r) f << R(r, 0) << ", " << R(r, 1) << ", " << R(r, 2) << ", " << t[r] << ",\n         ";
    f << "0.0, 0.0, 0.0, 1.0]\nrate_hz: 20\nresolution: [752, 480]\ncamera_model: pinhole\n"
      << "intrinsics: [458.654, 457.296, 367.215, 248.375] #fu, fv, cu, cv\n"
      << "distortion_model: radial-tangential\ndistortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, "
         "1.76187114e-05]\n"
      << extra;
  };
  EXPECT_FALSE(read_euroc_stereo_calibration(root));  // no files: not calibrated this way
  write("cam0", Rb0, t0, "");
  write("cam1", Rb1, t1, "");
  const auto c = read_euroc_stereo_calibration(root);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->size, cv::Size(752, 480));
  EXPECT_NEAR(c->bf(), c->right.P.at<double>(0, 0) * cv::norm(b_cam0), 1e-6);
  const cv::Vec3d X(0.3, 0.2, 2.5);  // in cam0
  const cv::Vec3d Xr = Rrel.t() * (X - b_cam0);
  std::vector<cv::Point2d> pl, pr, ul, ur;
  const cv::Mat zero = cv::Mat::zeros(3, 1, CV_64F);
  cv::projectPoints(std::vector<cv::Point3d>{cv::Point3d(X)}, zero, zero, c->left.K, c->left.D, pl);
  cv::projectPoints(std::vector<cv::Point3d>{cv::Point3d(Xr)}, zero, zero, c->right.K, c->right.D, pr);
  cv::undistortPoints(pl, ul, c->left.K, c->left.D, c->left.R, c->left.P);
  cv::undistortPoints(pr, ur, c->right.K, c->right.D, c->right.R, c->right.P);
  EXPECT_NEAR(ul[0].y, ur[0].y, 1e-3);
  const double z_rect = (cv::Matx33d((double*)c->left.R.clone().data) * X)[2];
  EXPECT_NEAR(ul[0].x - ur[0].x, c->bf() / z_rect, 1e-3);

  // Another camera model, a missing key, and cameras of two sizes are named.
  std::string text;
  {
    std::ifstream f(root + "/cam1/sensor.yaml");
    text.assign(std::istreambuf_iterator<char>(f), {});
  }
  auto expect_refused = [&](const std::string& body, const std::string& want) {
    std::ofstream(root + "/cam1/sensor.yaml") << body;
    try {
      read_euroc_stereo_calibration(root);
      ADD_FAILURE() << "accepted: " << want;
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("cam1"), std::string::npos) << e.what();
    }
  };
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  expect_refused(replace("camera_model: pinhole", "camera_model: omni"), "camera_model 'omni'");
  expect_refused(replace("distortion_model: radial-tangential", "distortion_model: equidistant"), "equidistant");
  expect_refused(replace("intrinsics: [458.654, 457.296, 367.215, 248.375]", "intrinsics: [458.654, 457.296]"),
                 "'intrinsics' holds 2 numbers");
  expect_refused(replace("resolution: [752, 480]", "resolution: [640, 480]"), "must match");
  // Cameras swapped: cam1 left of cam0.
  write("cam0", Rb1, t1, "");
  write("cam1", Rb0, t0, "");
  try {
    read_euroc_stereo_calibration(root);
    ADD_FAILURE() << "swapped cameras accepted";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("swapped"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace seamesh
