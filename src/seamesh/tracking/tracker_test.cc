#include "seamesh/tracking/tracker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <opencv2/core.hpp>
#include <optional>
#include <set>
#include <atomic>
#include <chrono>
#include <thread>

#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"
#ifdef SEAMESH_HAVE_IO
#include "seamesh/eval/ate.h"
#include "seamesh/io/dataset.h"
#endif

namespace seamesh {
namespace {

// The TUM fr1 settings shipped in settings/ (read, never written): the tests
// run the tracker exactly as users do.
Settings tum_fr1_settings() { return Settings::load(SEAMESH_SETTINGS_DIR "/tum_fr1.yaml"); }

TEST(TrackingOptions, ReadsOrbSlamKeysAndRejectsBadValues) {
  const TrackingOptions o = read_tracking_options(tum_fr1_settings());
  EXPECT_EQ(o.orb.n_features, 1000);
  EXPECT_DOUBLE_EQ(o.bf, 40.0);
  EXPECT_DOUBLE_EQ(o.th_depth, 40.0);
  EXPECT_DOUBLE_EQ(o.rolling_shutter_line_s, 3.0e-5);
  EXPECT_EQ(o.global_ba_iterations, 10);
  EXPECT_EQ(o.reinit_after_lost_frames, 60);
  EXPECT_EQ(read_tracking_options(Settings::from_string("%YAML:1.0\nTracking.reinit_after_lost_frames: 0\n"))
                .reinit_after_lost_frames,
            0);
  try {
    read_tracking_options(Settings::from_string("%YAML:1.0\nTracking.reinit_after_lost_frames: -1\n", "bad.yaml"));
    FAIL() << "no throw";
  } catch (const SettingsError& e) {
    EXPECT_NE(std::string(e.what()).find("Tracking.reinit_after_lost_frames"), std::string::npos);
  }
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
  const Settings s = tum_fr1_settings();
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
  const Settings s = tum_fr1_settings();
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
  const Settings s = tum_fr1_settings();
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

// A survey flying over mapped ground: the 150 real frames forward, back and
// forward again. With the revisit rule the later passes track the first
// pass's keyframes instead of making their own, and the trajectory does not
// suffer for it.
TEST(Tracker, RevisitsReuseOldKeyframesInsteadOfMakingNew) {
  const std::string path = testing::shared_data_dir() + "/tum_fr1_rpy_150";
  SEAMESH_REQUIRE_DATA(path + "/rgb.txt");
  const Settings s = tum_fr1_settings();
  auto ds = open_dataset(path, read_dataset_options(s));
  const Trajectory gt_all = *ds->ground_truth();
  // The replay order and its stamps, advanced by the original intervals.
  std::vector<size_t> order;
  for (size_t i = 0; i < ds->size(); ++i) order.push_back(i);
  for (size_t i = ds->size() - 1; i-- > 0;) order.push_back(i);
  for (size_t i = 1; i < ds->size(); ++i) order.push_back(i);
  std::vector<double> stamp(order.size(), ds->stamp_s(0));
  for (size_t k = 1; k < order.size(); ++k)
    stamp[k] = stamp[k - 1] + std::abs(ds->stamp_s(order[k]) - ds->stamp_s(order[k - 1]));
  Trajectory gt;
  for (size_t k = 0; k < order.size(); ++k) {
    const double t = ds->stamp_s(order[k]);
    const auto near = std::min_element(gt_all.begin(), gt_all.end(), [t](const StampedPose& a, const StampedPose& b) {
      return std::abs(a.stamp_s - t) < std::abs(b.stamp_s - t);
    });
    gt.push_back({stamp[k], near->T_world_cam});
  }
  struct Outcome {
    int later_keyframes = 0;
    double ate_m = 0;
  };
  auto run = [&](double distance_m) {
    TrackingOptions o = read_tracking_options(s);
    o.revisit_keyframe_distance_m = distance_m;
    o.global_ba_iterations = 0;
    Tracker t(read_camera(s), o, /*realtime=*/false);
    Outcome out;
    for (size_t k = 0; k < order.size(); ++k) {
      RgbdFrame f = ds->load(order[k]);
      f.depth_stamp_s += stamp[k] - f.stamp_s;
      f.stamp_s = stamp[k];
      const TrackResult r = t.track(f);
      if (r.new_keyframe && k >= ds->size()) ++out.later_keyframes;
    }
    t.check_invariants();
    out.ate_m = compute_ate(t.trajectory(), gt, AteOptions{}).stats.rmse;
    return out;
  };
  const Outcome off = run(0.0), on = run(TrackingOptions{}.revisit_keyframe_distance_m);
  EXPECT_GT(off.later_keyframes, 40);
  EXPECT_LE(on.later_keyframes, off.later_keyframes / 2) << "off: " << off.later_keyframes;
  EXPECT_LE(on.ate_m, off.ate_m + 0.01) << "off: " << off.ate_m;
}

// Real-time mode: local mapping in its own thread while the tracker goes on
// and another thread reads the map as the mesh stage does (keyframe poses,
// trajectory, keyframes). Every other frame is dropped, so the motion model
// bridges two-frame gaps. The ThreadSanitizer build runs this test.
TEST(Tracker, RealtimeLocalMappingWithConcurrentReaders) {
  const std::string path = testing::shared_data_dir() + "/tum_fr1_rpy_150";
  SEAMESH_REQUIRE_DATA(path + "/rgb.txt");
  const Settings s = tum_fr1_settings();
  auto ds = open_dataset(path, read_dataset_options(s));
  Tracker t(read_camera(s), read_tracking_options(s), /*realtime=*/true);
  std::atomic<bool> done{false};
  std::atomic<int> reads{0};
  std::thread reader([&] {
    while (!done) {
      const auto poses = t.keyframe_poses();
      for (const auto& [id, T] : poses) {
        const auto kf = t.keyframe(id);
        if (kf) {
          EXPECT_EQ(kf->id, id);
        }
      }
      (void)t.trajectory();
      (void)t.num_map_points();
      ++reads;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
  const size_t n = std::min<size_t>(ds->size(), 100);
  int tracked = 0, by_motion_model = 0;
  for (size_t i = 0; i < n; i += 2) {
    const TrackResult r = t.track(ds->load(i));
    if (r.state == TrackingState::kOk) ++tracked;
    if (r.method == "motion_model") ++by_motion_model;
  }
  done = true;
  reader.join();
  t.shutdown();
  t.check_invariants();
  EXPECT_GT(reads.load(), 0);
  EXPECT_EQ(tracked, static_cast<int>(n / 2));
  // Across the gaps the motion model still finds the frame: the fallbacks
  // (reference keyframe, relocalisation) are the exception.
  EXPECT_GE(by_motion_model, static_cast<int>(0.8 * n / 2)) << by_motion_model;
  const AteResult ate = compute_ate(t.trajectory(), *ds->ground_truth(), AteOptions{});
  EXPECT_LT(ate.stats.rmse, 0.04);
}

// The sequence tests/sanitizers/realtime_loop.sh renders for the real-time
// loop tests, named in SEAMESH_LOOP_SEQUENCE ("" when it is not set).
std::string loop_sequence_path() {
  const char* seq = std::getenv("SEAMESH_LOOP_SEQUENCE");
  return seq ? seq : "";
}

// Frames at the sequence's rate, as a camera delivers them: wait() after
// each frame sleeps until the next one is due.
class FramePacer {
 public:
  explicit FramePacer(const Dataset& ds)
      : period_s_(ds.size() > 1 ? (ds.load(1).stamp_s - ds.load(0).stamp_s) : 0.0),
        next_(std::chrono::steady_clock::now()) {}
  void wait() {
    next_ += std::chrono::microseconds(static_cast<long>(period_s_ * 1e6));
    std::this_thread::sleep_until(next_);
  }

 private:
  double period_s_;
  std::chrono::steady_clock::time_point next_;
};

// A loop closed in real-time mode: the closer's thread detects it, corrects
// the covisible window and the essential graph and runs its global BA while
// the tracker goes on with the next frames, and local mapping pauses for it.
// The sequence is a short `seamesh synth` loop flown 1.5 times (see
// tests/sanitizers/realtime_loop.sh, which renders it and names it in
// SEAMESH_LOOP_SEQUENCE; skipped without it). Frames are fed at the
// sequence's rate, as a camera would. At least one loop must close, frames
// must be tracked after it, and the ATE must be no worse than a sequential
// run without loop closing. The ThreadSanitizer build runs this test.
TEST(Tracker, RealtimeLoopClosureBesideTracking) {
  const std::string path = loop_sequence_path();
  if (path.empty()) GTEST_SKIP() << "SEAMESH_LOOP_SEQUENCE not set (tests/sanitizers/realtime_loop.sh sets it)";
  SEAMESH_REQUIRE_DATA(path + "/rgb.txt");
  const Settings s = Settings::load(path + "/settings.yaml");
  auto ds = open_dataset(path, read_dataset_options(s));
  TrackingOptions off = read_tracking_options(s);
  off.loop.enabled = false;
  double ate_off = 0;
  {
    Tracker t(read_camera(s), off, /*realtime=*/false);
    for (size_t i = 0; i < ds->size(); ++i) t.track(ds->load(i));
    t.shutdown();
    ate_off = compute_ate(t.trajectory(), *ds->ground_truth(), AteOptions{}).stats.rmse;
  }
  TrackingOptions on = read_tracking_options(s);
  on.loop.enabled = true;
  Tracker t(read_camera(s), on, /*realtime=*/true);
  ASSERT_TRUE(t.loop_closing_active()) << "no ORB vocabulary found";
  FramePacer pacer(*ds);
  size_t tracked_after_closure = 0, tracked = 0;
  for (size_t i = 0; i < ds->size(); ++i) {
    const RgbdFrame f = ds->load(i);
    const bool closed_before = t.num_loop_events() > 0;
    const TrackResult r = t.track(f);
    if (r.state == TrackingState::kOk) {
      ++tracked;
      tracked_after_closure += closed_before;
    }
    pacer.wait();
  }
  t.shutdown();
  t.check_invariants();
  const auto events = t.loop_events();
  ASSERT_GE(events.size(), 1u) << "no loop closed in real time";
  EXPECT_GE(tracked, ds->size() * 9 / 10);
  EXPECT_GT(tracked_after_closure, 0u) << "the closure came after the last frame";
  for (const auto& e : events) {
    EXPECT_EQ(e.kind, "loop");
    EXPECT_GT(e.inliers, 0);
    EXPECT_GT(e.longest_lock_ms, 0.0);
    // Published at the correction, then completed by its global BA.
    EXPECT_TRUE(e.global_ba_done);
    EXPECT_GT(e.global_ba_ms, 0.0);
    EXPECT_GE(e.corrected_frame_id, e.frame_id);
    EXPECT_GE(e.global_ba_frame_id, e.corrected_frame_id);
  }
  EXPECT_EQ(t.num_loop_global_bas_done(), events.size());
  const double ate_on = compute_ate(t.trajectory(), *ds->ground_truth(), AteOptions{}).stats.rmse;
  EXPECT_LE(ate_on, ate_off) << "real-time loop closing made the ATE worse";
  std::printf("real-time loop closing: %zu closure(s), ATE %.4f m (sequential, off: %.4f m), %zu frames tracked after the first\n",
              events.size(), ate_on, ate_off, tracked_after_closure);
}

// A map merge in real time, on the sequence of the test above: frames
// kSkipFrom..kSkipTo-1 never reach the tracker (the vehicle flew on unseen),
// so it is lost over ground it has not mapped and, after
// Tracking.reinit_after_lost_frames lost frames, starts map segment 1 at the
// last tracked pose, a few metres off. When segment 1 flies back over the
// start of segment 0 (the last third of the circuit), the closer recognises
// the place and merges the segments beside tracking. One segment and one
// trajectory must come out, consistent with the ground truth across the gap.
TEST(Tracker, RealtimeMapMergeBesideTracking) {
  const std::string path = loop_sequence_path();
  if (path.empty()) GTEST_SKIP() << "SEAMESH_LOOP_SEQUENCE not set (tests/sanitizers/realtime_loop.sh sets it)";
  SEAMESH_REQUIRE_DATA(path + "/rgb.txt");
  const Settings s = Settings::load(path + "/settings.yaml");
  auto ds = open_dataset(path, read_dataset_options(s));
  constexpr size_t kSkipFrom = 100, kSkipTo = 140;
  ASSERT_GT(ds->size(), kSkipTo + 100);
  TrackingOptions on = read_tracking_options(s);
  on.loop.enabled = true;
  on.reinit_after_lost_frames = 3;
  Tracker t(read_camera(s), on, /*realtime=*/true);
  ASSERT_TRUE(t.loop_closing_active()) << "no ORB vocabulary found";
  FramePacer pacer(*ds);
  int new_maps = 0;
  size_t tracked_in_1 = 0, tracked_after_merge = 0;
  for (size_t i = 0; i < ds->size(); ++i) {
    if (i == kSkipFrom) i = kSkipTo;
    const RgbdFrame f = ds->load(i);
    const bool merged_before = t.num_loop_events() > 0;
    const TrackResult r = t.track(f);
    new_maps += r.reason.find("new map") != std::string::npos;
    if (r.state == TrackingState::kOk) {
      tracked_in_1 += r.map_id == 1;
      tracked_after_merge += merged_before;
    }
    pacer.wait();
  }
  t.shutdown();
  t.check_invariants();
  EXPECT_EQ(new_maps, 1) << "the skip did not open one new segment";
  EXPECT_GT(tracked_in_1, 50u);
  const auto events = t.loop_events();
  ASSERT_GE(events.size(), 1u) << "no merge in real time";
  EXPECT_EQ(events.front().kind, "merge");
  EXPECT_EQ(events.front().map_from, 1);
  EXPECT_EQ(events.front().map_into, 0);
  EXPECT_GT(events.front().keyframes_moved, 10);
  EXPECT_GT(tracked_after_merge, 0u) << "the merge came after the last frame";
  for (const auto& e : events) {
    EXPECT_TRUE(e.global_ba_done);
    EXPECT_GE(e.corrected_frame_id, e.frame_id);
    EXPECT_GE(e.global_ba_frame_id, e.corrected_frame_id);
  }
  // One segment: every keyframe of segment 1 joined segment 0.
  for (const auto& [id, T] : t.keyframe_poses()) EXPECT_EQ(t.keyframe(id)->map_id, 0) << "keyframe " << id;
  // One trajectory: aligned once, both sides of the gap fit the ground truth.
  const double ate = compute_ate(t.trajectory(), *ds->ground_truth(), AteOptions{}).stats.rmse;
  EXPECT_LT(ate, 0.05);  // 0.25 m when an odometry edge joined the segments across the lost stretch
  std::printf("real-time merge: %zu event(s), first a %s at frame %ld (corrected at %ld, global BA done at %ld), "
              "%d keyframes moved %.2f m, ATE %.4f m, %zu frames tracked after it\n",
              events.size(), events.front().kind.c_str(), events.front().frame_id, events.front().corrected_frame_id,
              events.front().global_ba_frame_id, events.front().keyframes_moved, events.front().correction_m, ate,
              tracked_after_merge);
}

// A permanent loss: after Tracking.reinit_after_lost_frames lost frames, a
// view that cannot be relocalised (the scene mirrored left-right: same
// geometry, other descriptors) starts map segment 1, placed at the last
// tracked pose; the segments stay apart and both keep their gauge in the
// final global BA.
TEST(Tracker, NewMapSegmentAfterPermanentLoss) {
  const std::string path = testing::shared_data_dir() + "/tum_fr1_rpy_150";
  SEAMESH_REQUIRE_DATA(path + "/rgb.txt");
  const Settings s = tum_fr1_settings();
  auto ds = open_dataset(path, read_dataset_options(s));
  TrackingOptions opt = read_tracking_options(s);
  opt.reinit_after_lost_frames = 3;
  Tracker t(read_camera(s), opt, /*realtime=*/false);
  Pose last_pose = Pose::Identity();  // as track() returned it
  double stamp = 0;
  for (size_t i = 0; i < 30; ++i) {
    const RgbdFrame f = ds->load(i);
    const TrackResult r = t.track(f);
    ASSERT_EQ(r.state, TrackingState::kOk) << r.reason;
    ASSERT_TRUE(r.T_world_cam.has_value());
    EXPECT_EQ(r.map_id, 0);
    last_pose = *r.T_world_cam;
    stamp = f.stamp_s;
  }
  const double last_stamp = stamp;
  // The probe relocalises an earlier frame against keyframes made > 0.3 s from it.
  {
    const RgbdFrame f = ds->load(5);
    const RelocalisationProbe pr = t.probe_relocalisation(f, 0.3, 8);
    ASSERT_TRUE(pr.T_world_cam.has_value());
    const Pose tracked = t.trajectory()[5].T_world_cam;
    EXPECT_LT((pr.T_world_cam->translation() - tracked.translation()).norm(), 0.05);
    for (const auto& [id, score] : pr.ranked) EXPECT_GT(std::abs(t.keyframe(id)->stamp_s - f.stamp_s), 0.3);
  }
  RgbdFrame blank = ds->load(0);
  blank.color.setTo(cv::Scalar(0, 0, 0));
  blank.depth_m.setTo(std::numeric_limits<float>::quiet_NaN());
  for (int k = 0; k < 4; ++k) {
    blank.stamp_s = (stamp += 0.033);
    const TrackResult r = t.track(blank);
    EXPECT_NE(r.state, TrackingState::kOk);
    EXPECT_EQ(r.map_id, 0);  // no segment opened for frames without depth
  }
  int ok = 0, new_maps = 0;
  for (size_t i = 60; i < 80; ++i) {
    RgbdFrame f = ds->load(i);
    cv::flip(f.color, f.color, 1);
    cv::flip(f.depth_m, f.depth_m, 1);
    f.stamp_s = (stamp += 0.033);
    const TrackResult r = t.track(f);
    if (i == 60) {
      ASSERT_EQ(r.state, TrackingState::kOk) << r.reason;
      EXPECT_NE(r.reason.find("new map 1 after 4 lost frames"), std::string::npos) << r.reason;
      EXPECT_TRUE(r.new_keyframe);
      // Continuous in the file: the new segment starts at the last tracked
      // pose, where local BA has since moved it (it follows its reference
      // keyframe), not where it was first returned.
      Pose last_now = Pose::Identity();
      for (const auto& p : t.trajectory())
        if (p.stamp_s == last_stamp) last_now = p.T_world_cam;
      EXPECT_TRUE(r.T_world_cam->isApprox(last_now, 1e-9));
      EXPECT_LT((r.T_world_cam->translation() - last_pose.translation()).norm(), 0.03);
      const auto kf = t.keyframe(r.keyframe_id);
      ASSERT_TRUE(kf.has_value());
      EXPECT_EQ(kf->map_id, 1);
    }
    if (r.state == TrackingState::kOk) ++ok;
    new_maps += r.reason.find("new map") != std::string::npos;
    EXPECT_EQ(r.map_id, 1);
  }
  EXPECT_EQ(new_maps, 1);
  EXPECT_GE(ok, 18);
  t.check_invariants();
  const Pose origin1 = [&] {
    for (const auto& [id, T] : t.keyframe_poses())
      if (t.keyframe(id)->map_id == 1) return T;
    return Pose::Identity();
  }();
  t.shutdown();
  t.check_invariants();
  EXPECT_TRUE(t.keyframe_poses().at(0).isApprox(Pose::Identity()));
  for (const auto& [id, T] : t.keyframe_poses())
    if (t.keyframe(id)->map_id == 1) {
      EXPECT_TRUE(T.isApprox(origin1, 1e-9));  // the segment's origin fixes its gauge
      break;
    }
  EXPECT_EQ(t.trajectory().size(), 30u + 20u - (20u - ok));
}
#endif

}  // namespace
}  // namespace seamesh
