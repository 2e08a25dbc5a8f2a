#include "seamesh/tracking/map.h"

#include "seamesh/core/heap_tuning.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <thread>
#include <unistd.h>
#include <limits>
#include <opencv2/core.hpp>

#include "seamesh/tracking/matcher.h"

namespace seamesh::tracking {
namespace {

// A frame with n features (random descriptors), all with depth 2 m.
Frame make_test_frame(long id, int n, const Pose& T_cam_world, std::shared_ptr<FrameCamera> cam) {
  Frame f;
  f.id = id;
  f.cam = cam;
  f.T_cam_world = T_cam_world;
  cv::RNG rng(static_cast<uint64_t>(id + 1));
  f.features.descriptors = cv::Mat(n, 32, CV_8U);
  rng.fill(f.features.descriptors, cv::RNG::UNIFORM, 0, 256);
  for (int i = 0; i < n; ++i) {
    f.features.px.emplace_back(50 + (i * 37) % 540, 50 + (i * 53) % 380);
    f.features.octave.push_back(0);
    f.features.angle_deg.push_back(0);
    f.features.depth_m.push_back(2.0);
    f.features.u_right.push_back(f.features.px.back().x() - 20.0);
  }
  f.grid.build(f.features, cam->min_x, cam->max_x, cam->min_y, cam->max_y);
  f.points.assign(n, nullptr);
  f.outlier.assign(n, 0);
  return f;
}

std::shared_ptr<FrameCamera> test_camera() {
  return std::make_shared<FrameCamera>(
      FrameCamera::make(PinholeCamera(640, 480, 500, 500, 320, 240), 40.0, 3.0, ScalePyramid::make(8, 1.2)));
}

// The grid's window query against a scan of every feature: the same set,
// in the grid's order (cells row by row, index order within a cell).
TEST(FeatureGrid, WindowQueryFindsExactlyTheFeaturesInsideOnTheLevels) {
  Features f;
  cv::RNG rng(7);
  for (int i = 0; i < 2000; ++i) {
    // Some outside the bounds [10, 630) x [5, 470), which the grid leaves out.
    f.px.emplace_back(rng.uniform(0.0, 640.0), rng.uniform(0.0, 480.0));
    f.octave.push_back(rng.uniform(0, 8));
  }
  FeatureGrid grid;
  grid.build(f, 10, 630, 5, 470);
  const double inv_w = 64 / 620.0, inv_h = 48 / 465.0;  // the grid's 64 x 48 cells
  auto cell_of = [&](int i) {
    return static_cast<int>(std::floor((f.px[i].y() - 5) * inv_h)) * 64 +
           static_cast<int>(std::floor((f.px[i].x() - 10) * inv_w));
  };
  std::vector<int> got;
  for (int q = 0; q < 300; ++q) {
    const double u = rng.uniform(-20.0, 660.0), v = rng.uniform(-20.0, 500.0), r = rng.uniform(0.5, 60.0);
    const int lo = rng.uniform(-1, 8), hi = rng.uniform(-1, 8);
    grid.in_area(u, v, r, lo, hi, got);
    std::vector<int> want;
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector2d& p = f.px[i];
      if (p.x() < 10 || p.x() >= 630 || p.y() < 5 || p.y() >= 470) continue;
      if ((lo >= 0 && f.octave[i] < lo) || (hi >= 0 && f.octave[i] > hi)) continue;
      if (std::abs(p.x() - u) <= r && std::abs(p.y() - v) <= r) want.push_back(i);
    }
    std::stable_sort(want.begin(), want.end(), [&](int a, int b) { return cell_of(a) < cell_of(b); });
    ASSERT_EQ(got, want) << "query " << q << " at (" << u << ", " << v << ") r " << r << " levels " << lo << ".." << hi;
  }
  // A grid never built (a slimmed keyframe's) finds nothing.
  FeatureGrid empty;
  empty.in_area(320, 240, 50, -1, -1, got);
  EXPECT_TRUE(got.empty());
}

void expect_consistent(const Map& map) {
  for (const auto& [id, mp] : map.points()) {
    EXPECT_FALSE(mp->bad);
    for (const auto& [kf, idx] : mp->observations) {
      EXPECT_FALSE(kf->bad);
      EXPECT_EQ(kf->points[idx], mp);
    }
  }
  for (KeyFrame* kf : map.keyframes()) {
    for (size_t i = 0; i < kf->points.size(); ++i)
      if (kf->points[i]) {
        ASSERT_TRUE(kf->points[i]->observations.count(kf));
        EXPECT_EQ(kf->points[i]->observations.at(kf), static_cast<int>(i));
      }
    for (const auto& [o, w] : kf->connections) EXPECT_EQ(o->connections.at(kf), w);
  }
}

TEST(Map, ObservationsConnectionsAndErasure) {
  auto cam = test_camera();
  Map map;
  Pose T1 = Pose::Identity();
  T1.translation() = Eigen::Vector3d(-0.1, 0, 0);
  KeyFrame* a = map.add_keyframe(make_test_frame(0, 100, Pose::Identity(), cam));
  KeyFrame* b = map.add_keyframe(make_test_frame(1, 100, T1, cam));
  std::vector<MapPointPtr> pts;
  for (int i = 0; i < 40; ++i) {
    MapPointPtr mp = map.add_point(a->unproject_world(i), a);
    Map::add_observation(mp, a, i);
    Map::add_observation(mp, b, i + 10 < 100 ? i + 10 : i);
    mp->update_descriptor();
    mp->update_normal_and_depth();
    pts.push_back(mp);
  }
  Map::update_connections(b);
  EXPECT_EQ(a->connections.at(b), 40);
  EXPECT_EQ(b->connections.at(a), 40);
  expect_consistent(map);
  EXPECT_GT(pts[0]->max_distance, pts[0]->min_distance);
  EXPECT_NEAR(pts[0]->normal.norm(), 1.0, 1e-9);

  map.erase_point(pts[3]);
  EXPECT_TRUE(pts[3]->bad);
  EXPECT_EQ(map.num_points(), 39u);
  EXPECT_EQ(a->points[3], nullptr);
  map.replace_point(pts[4], pts[5]);
  EXPECT_TRUE(pts[4]->bad);
  EXPECT_EQ(pts[4]->replaced, pts[5]);
  EXPECT_EQ(map.num_points(), 38u);
  expect_consistent(map);
}

TEST(Map, CulledKeyframeFollowsItsParent) {
  auto cam = test_camera();
  Map map;
  KeyFrame* k0 = map.add_keyframe(make_test_frame(0, 60, Pose::Identity(), cam));
  Pose T1 = Pose::Identity();
  T1.translation() = Eigen::Vector3d(-0.2, 0, 0);
  KeyFrame* k1 = map.add_keyframe(make_test_frame(1, 60, T1, cam));
  Pose T2 = Pose::Identity();
  T2.translation() = Eigen::Vector3d(-0.25, 0.01, 0);
  KeyFrame* k2 = map.add_keyframe(make_test_frame(2, 60, T2, cam));
  for (int i = 0; i < 30; ++i) {
    MapPointPtr mp = map.add_point(k0->unproject_world(i), k0);
    for (KeyFrame* k : {k0, k1, k2}) Map::add_observation(mp, k, i);
  }
  MapPointPtr only_k2 = map.add_point(k2->unproject_world(50), k2);
  Map::add_observation(only_k2, k2, 50);
  for (KeyFrame* k : {k0, k1, k2}) Map::update_connections(k);
  const Pose T_k2_world = k2->T_cam_world();
  map.cull_keyframe(k2);
  EXPECT_TRUE(k2->bad);
  EXPECT_EQ(map.num_keyframes(), 2u);
  EXPECT_TRUE(only_k2->bad);  // its only observation is gone
  EXPECT_EQ(k0->connections.count(k2), 0u);
  expect_consistent(map);
  ASSERT_NE(k2->parent, nullptr);
  EXPECT_TRUE(k2->resolved_T_cam_world().isApprox(T_k2_world));
  // Moving the parent moves the culled keyframe rigidly with it.
  KeyFrame* parent = k2->parent;
  Pose moved = parent->T_cam_world();
  moved.translation() += Eigen::Vector3d(0, 0, 0.5);
  const Pose rel = T_k2_world * parent->T_cam_world().inverse();
  parent->set_pose(moved);
  EXPECT_TRUE(k2->resolved_T_cam_world().isApprox(rel * moved));
  // Keyframe 0 anchors the world and is never culled.
  map.cull_keyframe(k0);
  EXPECT_FALSE(k0->bad);
}

// A pose whose camera centre is c (no rotation).
Pose at(double x, double y, double z) {
  Pose T = Pose::Identity();
  T.translation() = -Eigen::Vector3d(x, y, z);
  return T;
}

// The per-segment counts and cumulative paths that the loop closer reads in
// O(1), against brute force over every keyframe.
TEST(Map, PerSegmentKeyframeCountsAndPaths) {
  auto cam = test_camera();
  Map map;
  auto live_in = [&](int map_id) {
    int n = 0;
    for (KeyFrame* k : map.keyframes()) n += k->map_id == map_id;
    return n;
  };
  KeyFrame* a0 = map.add_keyframe(make_test_frame(0, 10, at(0, 0, 0), cam));
  KeyFrame* a1 = map.add_keyframe(make_test_frame(1, 10, at(1, 0, 0), cam));
  KeyFrame* a2 = map.add_keyframe(make_test_frame(2, 10, at(1, 2, 0), cam));
  EXPECT_DOUBLE_EQ(a0->path_m, 0.0);
  EXPECT_DOUBLE_EQ(a1->path_m, 1.0);
  EXPECT_DOUBLE_EQ(a2->path_m, 3.0);
  EXPECT_EQ(map.num_keyframes_in_map(0), 3);
  map.cull_keyframe(a1);  // culled: still on the path, no longer live
  EXPECT_EQ(map.num_keyframes_in_map(0), live_in(0));
  EXPECT_EQ(map.num_keyframes_in_map(0), 2);
  KeyFrame* a3 = map.add_keyframe(make_test_frame(3, 10, at(1, 2, 3), cam));
  EXPECT_DOUBLE_EQ(a3->path_m, 6.0);
  // A new segment starts its own path.
  const int seg = map.start_new_map();
  KeyFrame* b0 = map.add_keyframe(make_test_frame(4, 10, at(10, 0, 0), cam));
  KeyFrame* b1 = map.add_keyframe(make_test_frame(5, 10, at(10, 0.5, 0), cam));
  EXPECT_EQ(b0->map_id, seg);
  EXPECT_TRUE(b0->map_origin);
  EXPECT_DOUBLE_EQ(b0->path_m, 0.0);
  EXPECT_DOUBLE_EQ(b1->path_m, 0.5);
  EXPECT_EQ(map.num_keyframes_in_map(seg), 2);
  EXPECT_EQ(map.num_keyframes_in_map(0), 3);
  EXPECT_EQ(map.num_keyframes_in_map(7), 0);
  EXPECT_EQ(map.keyframes_of_map(0), (std::vector<int>{0, 1, 2, 3}));
  // The merge: segment 1 joins 0, its path continued across the gap from a3
  // (centre (1, 2, 3)) to b0 (centre (10, 0, 0)).
  map.merge_map(seg, 0);
  const double gap = std::sqrt(81.0 + 4.0 + 9.0);
  EXPECT_EQ(b0->map_id, 0);
  EXPECT_FALSE(b0->map_origin);
  EXPECT_DOUBLE_EQ(b0->path_m, 6.0 + gap);
  EXPECT_DOUBLE_EQ(b1->path_m, 6.5 + gap);
  EXPECT_EQ(map.num_keyframes_in_map(0), live_in(0));
  EXPECT_EQ(map.num_keyframes_in_map(0), 5);
  EXPECT_EQ(map.num_keyframes_in_map(seg), 0);
  EXPECT_EQ(map.keyframes_of_map(0), (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_TRUE(map.keyframes_of_map(seg).empty());
  // The keyframes added next join the merged segment and go on along its path.
  EXPECT_EQ(map.current_map_id(), 0);
  KeyFrame* c = map.add_keyframe(make_test_frame(6, 10, at(10, 1.5, 0), cam));
  EXPECT_EQ(c->map_id, 0);
  EXPECT_FALSE(c->map_origin);
  EXPECT_DOUBLE_EQ(c->path_m, 7.5 + gap);
  EXPECT_EQ(map.num_keyframes_in_map(0), 6);
}

// normal_and_depth on a snapshot gives the bits update_normal_and_depth sets.
TEST(MapPoint, NormalAndDepthFromASnapshotIsUpdateNormalAndDepth) {
  auto cam = test_camera();
  Map map;
  std::vector<KeyFrame*> kfs;
  for (int k = 0; k < 4; ++k) {
    Pose T = at(0.3 * k, 0.1 * k * k, -0.05 * k);
    T.linear() = Eigen::AngleAxisd(0.1 * k, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
    kfs.push_back(map.add_keyframe(make_test_frame(k, 30, T, cam)));
  }
  for (int i = 0; i < 30; ++i) {
    MapPointPtr mp = map.add_point(kfs[1]->unproject_world(i), kfs[1]);
    for (int k = 0; k < 4; ++k) {
      kfs[k]->features.octave[i] = (i + k) % 3;
      Map::add_observation(mp, kfs[k], i);
    }
    mp->update_normal_and_depth();
    std::vector<Eigen::Vector3d> centres;
    for (KeyFrame* k : kfs) centres.push_back(k->camera_center());
    Eigen::Vector3d normal;
    double min_d = -1, max_d = -1;
    ASSERT_TRUE(MapPoint::normal_and_depth(mp->p_world, centres.data(), centres.size(), kfs[1]->camera_center(),
                                           kfs[1]->features.octave[i], cam->pyramid, normal, min_d, max_d));
    EXPECT_EQ(normal, mp->normal);
    EXPECT_EQ(min_d, mp->min_distance);
    EXPECT_EQ(max_d, mp->max_distance);
  }
  Eigen::Vector3d n;
  double a = 0, b = 0;
  EXPECT_FALSE(MapPoint::normal_and_depth(Eigen::Vector3d::Zero(), nullptr, 0, Eigen::Vector3d::Zero(), 0, cam->pyramid, n, a, b));
}

// A job holding the map in slices lets a waiting tracker in at its next
// slice boundary (and not before: the tracker's critical section runs
// between the two slices).
TEST(Map, YieldLetsTheWaitingTrackerIn) {
  Map map;
  std::atomic<int> stage{0};
  SlicedMapLock hold(map);
  std::thread tracker([&] {
    stage = 1;
    auto lock = map.lock_for_tracking();
    stage = 2;
  });
  while (stage.load() < 1) std::this_thread::yield();
  // The tracker is waiting (or about to): yield until it has been let in.
  while (!map.tracker_waiting()) std::this_thread::yield();
  hold.next_slice("the test's slice");
  EXPECT_EQ(stage.load(), 2);
  hold.unlock("the test's second slice");
  tracker.join();
  EXPECT_GE(hold.longest_slice_ms(), 0.0);
  // Nobody waiting: a slice boundary keeps the lock.
  std::unique_lock<std::mutex> lock(map.mutex);
  EXPECT_FALSE(map.yield(lock));
  EXPECT_TRUE(lock.owns_lock());
}

// A background step waits while the tracker is inside a frame, until it
// leaves; it waits once per frame and at most the bound given; between frames
// it does not wait.
TEST(FrameGate, HoldsABackgroundStepWhileTheTrackerIsInsideAFrame) {
  using Clock = std::chrono::steady_clock;
  auto ms_since = [](Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); };
  FrameGate gate;
  EXPECT_EQ(gate.frame(), -1);
  long seen = -1;
  auto t0 = Clock::now();
  gate.pass(seen, 60000.0);  // between frames: no wait
  EXPECT_LT(ms_since(t0), 30000.0);
  gate.enter(5);
  EXPECT_EQ(gate.frame(), 5);
  std::atomic<bool> passed{false};
  std::thread solver([&] {
    long s = -1;
    gate.pass(s, 60000.0);
    passed = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(passed.load()) << "the step went on while the tracker was inside its frame";
  gate.leave();
  solver.join();  // released by leave(), not by the 60 s bound
  EXPECT_TRUE(passed.load());
  // A frame that never ends: the first step waits out the bound, the next
  // ones of that frame go on at once; a new frame holds them again.
  gate.enter(6);
  t0 = Clock::now();
  gate.pass(seen, 20.0);
  EXPECT_GE(ms_since(t0), 19.0);
  EXPECT_EQ(seen, 6);
  t0 = Clock::now();
  gate.pass(seen, 60000.0);
  EXPECT_LT(ms_since(t0), 30000.0);
  gate.enter(7);
  t0 = Clock::now();
  gate.pass(seen, 20.0);
  EXPECT_GE(ms_since(t0), 19.0);
  EXPECT_EQ(seen, 7);
  gate.leave();
}

TEST(FrameGate, RunAtLowestPriorityRunsOnAnotherThreadAndRethrows) {
  const std::thread::id caller = std::this_thread::get_id();
  const id_t tid = static_cast<id_t>(syscall(SYS_gettid));
  const int nice_before = getpriority(PRIO_PROCESS, tid);
  std::thread::id ran_on;
  int nice_there = -100;
  run_at_lowest_priority([&] {
    ran_on = std::this_thread::get_id();
    nice_there = getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)));
  });
  EXPECT_NE(ran_on, caller);
  EXPECT_EQ(nice_there, 19);
  EXPECT_EQ(getpriority(PRIO_PROCESS, tid), nice_before);  // the caller's own is left alone
  EXPECT_THROW(run_at_lowest_priority([] { throw std::runtime_error("in the solve"); }), std::runtime_error);
}

TEST(FrameGate, RunAtLowestPriorityAllocatesFromAHeapArenaOfItsOwn) {
  const std::optional<unsigned> here = heap_arena_of_this_thread();
  if (!here) GTEST_SKIP() << "built with glibc's malloc, whose arenas cannot be chosen (SEAMESH_WITH_JEMALLOC)";
  std::optional<unsigned> there;
  run_at_lowest_priority([&] { there = heap_arena_of_this_thread(); });
  ASSERT_TRUE(there.has_value());
  EXPECT_NE(*there, *here);
  std::optional<unsigned> again;
  run_at_lowest_priority([&] { again = heap_arena_of_this_thread(); });
  EXPECT_EQ(again, there);  // one arena for every solve, not one more per solve
  EXPECT_EQ(heap_arena_of_this_thread(), here);
}

TEST(Matcher, ProjectionSearchFindsTheSamePointsInAShiftedFrame) {
  auto cam = test_camera();
  Frame last = make_test_frame(0, 200, Pose::Identity(), cam);
  Map map;
  KeyFrame* kf = map.add_keyframe(last);
  for (int i = 0; i < 200; ++i) {
    MapPointPtr mp = map.add_point(kf->unproject_world(i), kf);
    Map::add_observation(mp, kf, i);
    mp->update_descriptor();
    mp->update_normal_and_depth();
    last.points[i] = mp;
  }
  // The current frame sees the same features 4 px to the right (same descriptors).
  Frame cur = make_test_frame(0, 200, Pose::Identity(), cam);
  cur.id = 1;
  for (auto& p : cur.features.px) p.x() += 4;
  for (size_t i = 0; i < cur.size(); ++i) cur.features.u_right[i] = cur.features.px[i].x() - 20.0;
  cur.grid.build(cur.features, cam->min_x, cam->max_x, cam->min_y, cam->max_y);
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(4.0 * 2.0 / 500.0, 0, 0);  // a 4 px shift at 2 m
  cur.T_cam_world = T;
  const int n = search_from_last_frame(cur, last, 7.0);
  EXPECT_GE(n, 190);
  int right = 0;
  for (size_t i = 0; i < cur.size(); ++i) right += cur.points[i] == last.points[i];
  EXPECT_EQ(right, n);
}

TEST(Hamming, CountsDifferingBits) {
  uchar a[32] = {0}, b[32] = {0};
  b[0] = 0xFF;
  b[31] = 0x01;
  EXPECT_EQ(hamming(a, b), 9);
  EXPECT_EQ(hamming(a, a), 0);
}

TEST(LookupDepth, ReadsTheRawPixelAndFollowsCameraMotion) {
  const PinholeCamera camera(640, 480, 517.3, 516.5, 318.6, 255.3);
  cv::Mat depth(480, 640, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  depth(cv::Rect(300, 200, 40, 40)).setTo(2.0f);
  const Eigen::Vector2d px(310, 210);
  EXPECT_DOUBLE_EQ(lookup_depth(camera, depth, px, px, nullptr), 2.0);
  EXPECT_LT(lookup_depth(camera, depth, Eigen::Vector2d(100, 100), Eigen::Vector2d(100, 100), nullptr), 0);
  // A rotation about y of 3 degrees moves the patch by about 27 px in the
  // depth image: the keypoint at 310 now reads it only through the motion.
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(3.0 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector2d px2(290, 210);  // ray lands near u = 290 + 27 in the depth image
  EXPECT_LT(lookup_depth(camera, depth, px2, px2, nullptr), 0);
  const double d = lookup_depth(camera, depth, px2, px2, &T);
  ASSERT_GT(d, 0);
  // The depth-camera point carried back into the colour camera: z changes by
  // the rotation only slightly.
  EXPECT_NEAR(d, 2.0, 0.01);
}

// Occlusion edges: a near box (1.0 m) before a wall (2.0 m) whose depth
// slopes gently. Keypoints within edge_px of the box's outline get no depth,
// on either side; the slope, a hole and pixels farther away keep theirs.
TEST(LookupDepth, KeypointsOnAnOcclusionEdgeGetNoDepth) {
  const PinholeCamera camera(640, 480, 517.3, 516.5, 318.6, 255.3);
  cv::Mat depth(480, 640, CV_32F);
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) depth.at<float>(y, x) = 2.0f + 0.002f * x;  // 1 % over 4 px at most
  depth(cv::Rect(200, 200, 100, 100)).setTo(1.0f);
  depth(cv::Rect(400, 100, 20, 20)).setTo(std::numeric_limits<float>::quiet_NaN());
  auto at = [&](double u, double v, int edge_px) {
    const Eigen::Vector2d px(u, v);
    return lookup_depth(camera, depth, px, px, nullptr, edge_px);
  };
  EXPECT_DOUBLE_EQ(at(250, 250, 4), 1.0);   // inside the box
  EXPECT_LT(at(202, 250, 4), 0);            // on the box, 2 px inside its edge
  EXPECT_LT(at(196, 250, 4), 0);            // on the wall, 4 px outside it
  EXPECT_GT(at(195, 250, 4), 2.0);          // 5 px outside: its own depth
  EXPECT_GT(at(202, 250, 0), 0);            // edge_px 0: every valid pixel
  EXPECT_GT(at(398, 110, 4), 2.0);          // beside a hole, on the slope
  EXPECT_TRUE(on_depth_edge(depth, 299, 299, 1.0f, 1));
  EXPECT_FALSE(on_depth_edge(depth, 500, 300, depth.at<float>(300, 500), 32));
}

TEST(RollingShutter, RaysAreRotatedBackToTheMiddleRowInstant) {
  const PinholeCamera camera(640, 480, 517.3, 516.5, 318.6, 255.3);
  const Eigen::Vector3d rate(0.2, -0.8, 0.3);  // rad/s
  const double line_s = 3e-5;
  const Eigen::Vector3d p_mid(0.3, 0.35, 2.0);  // point in the camera frame at the middle-row instant
  // Find the row at which the rolling shutter saw it (fixed point: row time
  // depends on the row), then check the correction returns the middle-row pixel.
  Eigen::Vector2d px = camera.project_undistorted(p_mid);
  for (int it = 0; it < 20; ++it) {
    const double tau = (px.y() - 240.0) * line_s;
    const Eigen::Vector3d phi = rate * tau;
    const Eigen::Vector3d p_row = Eigen::AngleAxisd(phi.norm(), phi.normalized()) * p_mid;
    px = camera.project_undistorted(p_row);
  }
  const Eigen::Vector2d expect = camera.project_undistorted(p_mid);
  ASSERT_GT((px - expect).norm(), 1.0);  // the effect is visible at this rate
  EXPECT_LT((rolling_shutter_correct(camera, px, px.y(), rate, line_s) - expect).norm(), 1e-6);
  // The middle row and a global shutter are left as they are.
  const Eigen::Vector2d mid(100, 240);
  EXPECT_LT((rolling_shutter_correct(camera, mid, 240, rate, line_s) - mid).norm(), 1e-12);
  EXPECT_LT((rolling_shutter_correct(camera, px, px.y(), rate, 0.0) - px).norm(), 1e-12);
}

}  // namespace
}  // namespace seamesh::tracking
