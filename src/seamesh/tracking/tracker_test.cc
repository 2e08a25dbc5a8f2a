#include "seamesh/tracking/tracker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>

#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"
#ifdef SEAMESH_HAVE_IO
#include "seamesh/eval/ate.h"
#include "seamesh/io/dataset.h"
#endif

namespace seamesh {
namespace {

const char* kTumFr1 = R"(%YAML:1.0
Camera.fx: 517.306408
Camera.fy: 516.469215
Camera.cx: 318.643040
Camera.cy: 255.313989
Camera.k1: 0.262383
Camera.k2: -0.953104
Camera.p1: -0.005358
Camera.p2: 0.002628
Camera.k3: 1.163314
Camera.width: 640
Camera.height: 480
Camera.bf: 40.0
ThDepth: 40.0
DepthMapFactor: 5000.0
ORBextractor.nFeatures: 1000
ORBextractor.scaleFactor: 1.2
ORBextractor.nLevels: 8
ORBextractor.iniThFAST: 20
ORBextractor.minThFAST: 7
Tracking.rolling_shutter_line_s: 3.0e-5
)";

TEST(TrackingOptions, ReadsOrbSlamKeysAndRejectsBadValues) {
  const TrackingOptions o = read_tracking_options(Settings::from_string(kTumFr1, "tum.yaml"));
  EXPECT_EQ(o.orb.n_features, 1000);
  EXPECT_DOUBLE_EQ(o.bf, 40.0);
  EXPECT_DOUBLE_EQ(o.th_depth, 40.0);
  EXPECT_DOUBLE_EQ(o.rolling_shutter_line_s, 3.0e-5);
  EXPECT_EQ(o.global_ba_iterations, 10);
  try {
    read_tracking_options(Settings::from_string("%YAML:1.0\nORBextractor.nLevels: 0\n", "bad.yaml"));
    FAIL() << "no throw";
  } catch (const SettingsError& e) {
    EXPECT_NE(std::string(e.what()).find("ORBextractor.nLevels"), std::string::npos);
  }
  EXPECT_THROW(read_tracking_options(Settings::from_string("%YAML:1.0\nORBextractor.iniThFAST: 5\nORBextractor.minThFAST: 9\n")),
               SettingsError);
}

TEST(Tracker, WrongImageSizeIsAnErrorNamingTheFrame) {
  const Settings s = Settings::from_string(kTumFr1);
  Tracker t(read_camera(s), read_tracking_options(s));
  RgbdFrame f;
  f.index = 3;
  f.color_path = "rgb/x.png";
  f.color = cv::Mat(100, 100, CV_8UC3, cv::Scalar(0));
  try {
    t.track(f);
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 3"), std::string::npos);
  }
}

TEST(Tracker, TexturelessFramesAreNotInitialisedNotFatal) {
  const Settings s = Settings::from_string(kTumFr1);
  Tracker t(read_camera(s), read_tracking_options(s));
  RgbdFrame f;
  f.color = cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 90, 90));
  f.depth_m = cv::Mat(480, 640, CV_32F, cv::Scalar(1.0f));
  for (int i = 0; i < 3; ++i) {
    f.index = i;
    const TrackResult r = t.track(f);
    EXPECT_EQ(r.state, TrackingState::kNotInitialized);
    EXPECT_FALSE(r.T_world_cam.has_value());
    EXPECT_FALSE(r.reason.empty());
  }
}

#ifdef SEAMESH_HAVE_IO
TEST(Tracker, TumFr1Rpy150EndToEnd) {
  const std::string path = testing::shared_data_dir() + "/tum_fr1_rpy_150";
  SEAMESH_REQUIRE_DATA(path + "/rgb.txt");
  const Settings s = Settings::from_string(kTumFr1);
  auto ds = open_dataset(path, read_dataset_options(s));
  Tracker t(read_camera(s), read_tracking_options(s), /*realtime=*/false);
  int not_ok = 0;
  std::set<int> seen_kf;
  for (size_t i = 0; i < ds->size(); ++i) {
    const TrackResult r = t.track(ds->load(i));
    if (r.state != TrackingState::kOk) ++not_ok;
    if (r.new_keyframe) {
      EXPECT_TRUE(seen_kf.insert(r.keyframe_id).second);
    }
    if (i % 25 == 0) t.check_invariants();
  }
  t.check_invariants();
  EXPECT_EQ(not_ok, 0);
  const Trajectory est = t.trajectory();
  EXPECT_EQ(est.size(), ds->size());
  const AteResult ate = compute_ate(est, *ds->ground_truth(), AteOptions{});
  // ORB-SLAM2 gets 0.025-0.034 m here; the target is 0.020 m (measured
  // 0.015 m after the final BA with the rolling-shutter correction).
  EXPECT_LT(ate.stats.rmse, 0.03);
  EXPECT_EQ(t.keyframe_poses().size(), seen_kf.size());
  EXPECT_TRUE(t.keyframe_poses().at(0).isApprox(Pose::Identity()));

  // Relocalisation: blank frames lose tracking (a state, not an error), then
  // an earlier view is recognised and its pose recovered.
  RgbdFrame blank = ds->load(0);
  blank.color.setTo(cv::Scalar(0, 0, 0));
  blank.depth_m.setTo(std::numeric_limits<float>::quiet_NaN());
  for (int k = 0; k < 3; ++k) {
    blank.stamp_s += 0.033;
    const TrackResult r = t.track(blank);
    EXPECT_NE(r.state, TrackingState::kOk);
    EXPECT_FALSE(r.T_world_cam.has_value());
  }
  const size_t again = 60;
  const TrackResult r = t.track(ds->load(again));
  ASSERT_EQ(r.state, TrackingState::kOk) << r.reason;
  const Pose before = est[again].T_world_cam;
  EXPECT_LT((r.T_world_cam->translation() - before.translation()).norm(), 0.10);
  EXPECT_LT(rotation_angle_rad(r.T_world_cam->linear() * before.linear().transpose()), 5.0 * M_PI / 180);
  t.check_invariants();

  // The final global BA moves the keyframes, and the frames follow them.
  t.shutdown();
  const auto g = t.global_ba_stats();
  EXPECT_EQ(g.keyframes, t.num_keyframes());
  EXPECT_GT(g.observations, 1000);
  EXPECT_LT(g.outliers, g.observations / 10);
  t.check_invariants();
  const Trajectory after = t.trajectory();
  EXPECT_EQ(after.size(), ds->size() + 1);  // the relocalised frame too
  const AteResult ate_after = compute_ate(after, *ds->ground_truth(), AteOptions{});
  EXPECT_LT(ate_after.stats.rmse, 0.02);
  EXPECT_TRUE(t.keyframe_poses().at(0).isApprox(Pose::Identity()));
  t.shutdown();  // idempotent
  EXPECT_EQ(t.global_ba_stats().observations, g.observations);
}
#endif

}  // namespace
}  // namespace seamesh
