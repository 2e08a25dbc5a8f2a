#include "seamesh/synth/sequence.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/core/settings.h"
#include "seamesh/core/testing.h"
#include "seamesh/io/dataset.h"

namespace seamesh {
namespace {

SynthOptions small_options() {
  SynthOptions o;
  o.frames = 40;
  o.width = 320;
  o.height = 240;
  o.fx = o.fy = 262.5;
  o.rocks = 8;
  o.markers = 3;
  o.pebbles_per_m2 = 30;
  o.seabed_cell_m = 0.1;
  o.texel_m = 0.01;
  o.threads = 2;
  return o;
}

// Bilinear depth at a sub-pixel position, or NaN when a neighbour is empty.
float depth_at(const cv::Mat& d, double u, double v) {
  const int x = (int)std::floor(u), y = (int)std::floor(v);
  if (x < 0 || y < 0 || x + 1 >= d.cols || y + 1 >= d.rows) return NAN;
  const double ax = u - x, ay = v - y;
  const float a = d.at<float>(y, x), b = d.at<float>(y, x + 1), c = d.at<float>(y + 1, x), e = d.at<float>(y + 1, x + 1);
  return (float)((1 - ay) * ((1 - ax) * a + ax * b) + ay * ((1 - ax) * c + ax * e));
}

TEST(SynthSequence, GroundTruthIsConsistentWithTheRendering) {
  // A surface point seen in frame i at depth d, moved to frame j with the
  // ground-truth poses, lands where frame j's rendering shows that surface
  // at the predicted depth (except where something occludes it).
  const SynthSequence seq(small_options());
  const PinholeCamera cam = seq.camera();
  for (auto [i, j] : std::vector<std::pair<int, int>>{{0, 5}, {10, 30}, {39, 20}}) {
    const RgbdFrame fi = seq.frame(i);
    const RgbdFrame fj = seq.frame(j);
    const Pose T_j_i = seq.T_world_cam(j).inverse() * seq.T_world_cam(i);
    int tested = 0, agree = 0;
    for (int v = 5; v < cam.height(); v += 7)
      for (int u = 5; u < cam.width(); u += 7) {
        const float d = fi.depth_m.at<float>(v, u);
        if (!(d > 0)) continue;
        const Eigen::Vector3d p_j = T_j_i * cam.unproject_undistorted(Eigen::Vector2d(u, v), d);
        if (p_j.z() < 0.1) continue;
        const Eigen::Vector2d px = cam.project_undistorted(p_j);
        const float dj = depth_at(fj.depth_m, px.x(), px.y());
        if (std::isnan(dj)) continue;
        ++tested;
        if (std::abs(dj - p_j.z()) < 0.01) ++agree;
      }
    EXPECT_GT(tested, 300) << i << "->" << j;
    EXPECT_GT(agree, 0.93 * tested) << i << "->" << j << ": " << agree << " of " << tested;
  }
}

TEST(SynthSequence, FrameDepthIsQuantisedAndRangeLimited) {
  SynthOptions o = small_options();
  o.max_depth_m = 3.0;
  const SynthSequence seq(o);
  const RgbdFrame f = seq.frame(3);
  const RenderResult exact = seq.render_exact(3);
  ASSERT_EQ(f.depth_m.type(), CV_32F);
  ASSERT_EQ(f.color.type(), CV_8UC3);
  int valid = 0, cut = 0;
  for (int y = 0; y < f.depth_m.rows; ++y)
    for (int x = 0; x < f.depth_m.cols; ++x) {
      const float d = f.depth_m.at<float>(y, x), e = exact.depth_m.at<float>(y, x);
      if (e > 3.0f) {
        EXPECT_TRUE(std::isnan(d));
        ++cut;
      } else if (e > 0) {
        EXPECT_NEAR(d, e, 0.5 / 5000 + 1e-6);
        ++valid;
      }
    }
  EXPECT_GT(valid, 1000);
  EXPECT_GT(cut, 1000);  // the far part of a forward-down view is beyond 3 m
  EXPECT_THROW(seq.frame(o.frames), Error);
}

TEST(SynthSequence, WritesReadableTumLayoutDeterministically) {
  const SynthOptions o = small_options();
  const std::string dir = testing::make_temp_dir("synth_seq");
  const SynthSummary sum = generate_sequence(o, dir);
  EXPECT_EQ(sum.frames, 40u);
  for (const char* f : {"rgb.txt", "depth.txt", "associations.txt", "groundtruth.txt", "settings.yaml", "markers.csv",
                        "scene_preview.png"})
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + f)) << f;

  // rgb.txt: comments, then increasing stamps 1/fps apart with 6 decimals.
  std::ifstream rgb(dir + "/rgb.txt");
  std::string line;
  std::vector<double> stamps;
  while (std::getline(rgb, line)) {
    if (line.empty() || line[0] == '#') continue;
    const std::string stamp = line.substr(0, line.find(' '));
    EXPECT_EQ(stamp.size() - stamp.find('.') - 1, 6u) << line;
    EXPECT_EQ(line.substr(line.find(' ') + 1), "rgb/" + stamp + ".png");
    stamps.push_back(std::stod(stamp));
  }
  ASSERT_EQ(stamps.size(), 40u);
  EXPECT_DOUBLE_EQ(stamps[0], 1000000000.0);
  for (size_t i = 1; i < stamps.size(); ++i) EXPECT_NEAR(stamps[i] - stamps[i - 1], 1.0 / 30, 2e-6);

  // Depth PNGs are 16-bit, metres * 5000.
  const cv::Mat d16 = cv::imread(dir + "/depth/1000000000.000000.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(d16.type(), CV_16U);
  const SynthSequence seq(o);
  const RgbdFrame f0 = seq.frame(0);
  int checked = 0;
  for (int y = 0; y < d16.rows; y += 9)
    for (int x = 0; x < d16.cols; x += 9) {
      const float d = f0.depth_m.at<float>(y, x);
      const uint16_t raw = d16.at<uint16_t>(y, x);
      if (std::isnan(d)) {
        EXPECT_EQ(raw, 0);
      } else {
        EXPECT_EQ(raw, (uint16_t)std::lround(d * 5000.0));
        ++checked;
      }
    }
  EXPECT_GT(checked, 100);

  // settings.yaml is an ORB-SLAM2 settings file seamesh reads.
  const Settings s = Settings::load(dir + "/settings.yaml");
  const PinholeCamera cam = read_camera(s);
  EXPECT_DOUBLE_EQ(cam.fx(), 262.5);
  EXPECT_EQ(cam.width(), 320);
  EXPECT_DOUBLE_EQ(s.get_double("DepthMapFactor"), 5000.0);
  EXPECT_EQ(s.get_int("ORBextractor.nFeatures"), 1000);
  EXPECT_EQ(s.get_int("ORBextractor.nLevels"), 8);
  EXPECT_EQ(s.get_int("Tracking.depth_edge_px"), 0);  // rendered depth: no registration error

  // The project's reader opens it, and gives back exactly the streamed frames and poses.
  const auto ds = open_dataset(dir);
  ASSERT_EQ(ds->size(), 40u);
  const auto gt = ds->ground_truth();
  ASSERT_TRUE(gt.has_value());
  ASSERT_EQ(gt->size(), 40u);
  for (size_t i : {0u, 17u, 39u}) {
    const RgbdFrame a = ds->load(i), b = seq.frame(i);
    EXPECT_EQ(cv::norm(a.color, b.color, cv::NORM_INF), 0) << "frame " << i;
    cv::Mat da = a.depth_m.clone(), db = b.depth_m.clone();
    da.setTo(0, da != da);
    db.setTo(0, db != db);
    EXPECT_LT(cv::norm(da, db, cv::NORM_INF), 1e-6) << "frame " << i;
    const Pose Tg = (*gt)[i].T_world_cam, Ts = seq.T_world_cam(i);
    EXPECT_LT((Tg.translation() - Ts.translation()).norm(), 2e-6);
    EXPECT_LT(rotation_angle_rad(Tg.linear().transpose() * Ts.linear()), 1e-7);
  }

  // Same seed, one thread: the same bytes. Another seed: different images.
  SynthOptions o1 = o;
  o1.threads = 1;
  const std::string dir1 = testing::make_temp_dir("synth_seq1");
  generate_sequence(o1, dir1);
  auto bytes = [](const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  for (const char* rel : {"rgb/1000000000.500000.png", "depth/1000000001.000000.png", "groundtruth.txt"})
    EXPECT_EQ(bytes(dir + "/" + rel), bytes(dir1 + "/" + rel)) << rel;
  SynthOptions o2 = o;
  o2.seed = 2;
  const SynthSequence other(o2);
  EXPECT_GT(cv::norm(other.frame(0).color, f0.color, cv::NORM_L1), 0);

  // Writing again over our own output replaces it; a foreign folder is refused.
  EXPECT_NO_THROW(generate_sequence(o, dir));
  const std::string foreign = testing::make_temp_dir("synth_foreign");
  std::ofstream(foreign + "/notes.txt") << "keep me";
  EXPECT_THROW(generate_sequence(o, foreign), IoError);
}

TEST(SynthSequence, MarkersAreSeenAndTheLoopRevisitsThem) {
  // The default loop at reduced resolution: every marker is in view in some
  // frame, and at least one is seen both on the first lap and on the revisit.
  SynthOptions o = small_options();
  o.frames = 300;
  o.markers = 4;
  const SynthSequence seq(o);
  const PinholeCamera cam = seq.camera();
  const size_t revisit_from = (size_t)(o.frames / o.loop_laps);
  int revisited = 0;
  for (const auto& m : seq.scene().markers) {
    bool early = false, late = false, any = false;
    for (size_t i = 0; i < seq.size(); i += 3) {
      const Eigen::Vector3d p = seq.T_world_cam(i).inverse() * m.top_center_world;
      if (p.z() < 0.2) continue;
      const Eigen::Vector2d px = cam.project_undistorted(p);
      if (px.x() < 10 || px.y() < 10 || px.x() > cam.width() - 10 || px.y() > cam.height() - 10) continue;
      any = true;
      if (i < (size_t)(0.3 * o.frames)) early = true;
      if (i >= revisit_from) late = true;
    }
    EXPECT_TRUE(any) << "marker " << m.label << " never in view";
    if (early && late) ++revisited;
  }
  EXPECT_GE(revisited, 1);
}

TEST(SynthSequence, OrbFeaturesTrackBetweenFramesAtTheGroundTruthMotion) {
  // The texture must give an ORB tracker (ORB-SLAM2 settings: 1000 features,
  // 8 levels, 1.2) plenty of corners, and consecutive frames must match
  // where the ground truth says: a match counts as correct when the keypoint
  // of frame i, lifted with its depth and moved with the GT poses, lands
  // within 3 px of its match in frame i+2.
  SynthOptions o = small_options();
  o.width = 640;
  o.height = 480;
  o.fx = o.fy = 525;
  o.frames = 12;
  const SynthSequence seq(o);
  const PinholeCamera cam = seq.camera();
  cv::Ptr<cv::ORB> orb = cv::ORB::create(1000, 1.2f, 8, 31, 0, 2, cv::ORB::HARRIS_SCORE, 31, 20);
  cv::BFMatcher matcher(cv::NORM_HAMMING, true);
  for (int i : {0, 8}) {
    const RgbdFrame a = seq.frame(i), b = seq.frame(i + 2);
    cv::Mat ga, gb, da, db;
    cv::cvtColor(a.color, ga, cv::COLOR_BGR2GRAY);
    cv::cvtColor(b.color, gb, cv::COLOR_BGR2GRAY);
    std::vector<cv::KeyPoint> ka, kb;
    orb->detectAndCompute(ga, cv::noArray(), ka, da);
    orb->detectAndCompute(gb, cv::noArray(), kb, db);
    EXPECT_GT(ka.size(), 900u) << "frame " << i;
    std::vector<cv::DMatch> matches;
    matcher.match(da, db, matches);
    const Pose T_b_a = seq.T_world_cam(i + 2).inverse() * seq.T_world_cam(i);
    int with_depth = 0, correct = 0;
    for (const auto& m : matches) {
      const cv::Point2f pa = ka[m.queryIdx].pt, pb = kb[m.trainIdx].pt;
      const float d = a.depth_m.at<float>((int)std::lround(pa.y), (int)std::lround(pa.x));
      if (!(d > 0)) continue;
      ++with_depth;
      const Eigen::Vector2d pred = cam.project_undistorted(T_b_a * cam.unproject_undistorted({pa.x, pa.y}, d));
      if ((pred - Eigen::Vector2d(pb.x, pb.y)).norm() < 3.0) ++correct;
    }
    std::cout << "ORB frame " << i << ": " << ka.size() << " kp, " << matches.size() << " matches, " << correct << " correct of " << with_depth << "\n";
    EXPECT_GT(correct, 300) << "frame " << i << ": " << correct << " correct of " << matches.size();
    EXPECT_GT(correct, 0.6 * with_depth) << "frame " << i;
  }
}

#ifdef SEAMESH_HAVE_WATER
TEST(SynthSequence, WaterDegradesColourNotGeometry) {
  SynthOptions o = small_options();
  const SynthSequence clean(o);
  o.water = "5";
  const SynthSequence murky(o);
  cv::Mat clean_ref;
  const RgbdFrame a = clean.frame(4), b = murky.frame(4, &clean_ref);
  EXPECT_EQ(cv::norm(a.color, clean_ref, cv::NORM_INF), 0);  // same scene before the water
  EXPECT_GT(cv::norm(a.color, b.color, cv::NORM_L1) / a.color.total(), 10.0);
  cv::Mat da = a.depth_m.clone(), db = b.depth_m.clone();
  da.setTo(0, da != da);
  db.setTo(0, db != db);
  EXPECT_EQ(cv::norm(da, db, cv::NORM_INF), 0);
  // Coastal water absorbs red: the red share of the image drops.
  const cv::Scalar ma = cv::mean(a.color), mb = cv::mean(b.color);
  EXPECT_LT(mb[2] / (mb[0] + mb[1] + mb[2]), ma[2] / (ma[0] + ma[1] + ma[2]));
}
#endif

}  // namespace
}  // namespace seamesh

namespace seamesh {
namespace {

TEST(SynthStereo, RightCameraMatchesTheLeftThroughTheTrueDisparity) {
  SynthOptions o = small_options();
  o.frames = 3;
  o.stereo_baseline_m = 0.12;
  o.blur_sigma_px = 0;
  const SynthSequence seq(o);
  cv::Mat disparity;
  const RgbdFrame f = seq.frame(1, nullptr, &disparity);
  ASSERT_EQ(f.right.size(), f.color.size());
  ASSERT_EQ(disparity.type(), CV_32FC1);
  EXPECT_GT(cv::norm(f.color, f.right, cv::NORM_L1), 0.0);
  // disparity = fx b / z, where depth has a value; NaN where it has none.
  size_t n = 0, same = 0;
  for (int y = 0; y < f.color.rows; ++y)
    for (int x = 0; x < f.color.cols; ++x) {
      const float z = f.depth_m.at<float>(y, x), d = disparity.at<float>(y, x);
      if (std::isnan(z)) {
        EXPECT_TRUE(std::isnan(d));
        continue;
      }
      EXPECT_NEAR(d, o.fx * 0.12 / z, 1e-3 * d);
      // The left pixel is seen at x - d in the right image (whole pixels:
      // most of the seabed's texture agrees within a few grey levels).
      const int xr = (int)std::lround(x - d);
      if (xr < 0) continue;
      ++n;
      const cv::Vec3b a = f.color.at<cv::Vec3b>(y, x), b = f.right.at<cv::Vec3b>(y, xr);
      if (std::abs(a[1] - b[1]) <= 12) ++same;
    }
  ASSERT_GT(n, 1000u);
  EXPECT_GT((double)same / n, 0.8);
  // The right camera sits baseline metres along the left one's x axis.
  EXPECT_NEAR(seq.T_left_right().translation().x(), 0.12, 1e-12);
}

TEST(SynthStereo, WritesRightImagesDisparityAndStereoSettings) {
  SynthOptions o = small_options();
  o.frames = 2;
  o.stereo_baseline_m = 0.1;
  const std::string dir = testing::make_temp_dir("synth_stereo");
  generate_sequence(o, dir);
  auto ds = open_dataset(dir);
  EXPECT_TRUE(ds->has_right());
  EXPECT_TRUE(ds->has_depth());
  const RgbdFrame f = ds->load(1);
  EXPECT_EQ(f.right.size(), f.color.size());
  const cv::Mat disp = cv::imread(dir + "/disparity/" + fmt::format("{:.6f}", ds->stamp_s(1)) + ".tiff",
                                  cv::IMREAD_UNCHANGED);
  ASSERT_EQ(disp.type(), CV_32FC1);
  const Settings s = Settings::load(dir + "/settings.yaml");
  EXPECT_NEAR(s.get_double("Camera.bf"), o.fx * 0.1, 1e-6);
  EXPECT_EQ(s.get_string("StereoDepth.enable"), "on");
}

}  // namespace
}  // namespace seamesh
