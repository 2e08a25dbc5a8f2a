#include "seamesh/tracking/loop_closing.h"

#include <gtest/gtest.h>

#include <cmath>

namespace seamesh::tracking {
namespace {

std::shared_ptr<FrameCamera> test_camera() {
  return std::make_shared<FrameCamera>(
      FrameCamera::make(PinholeCamera(640, 480, 500, 500, 320, 240), 40.0, 3.0, ScalePyramid::make(8, 1.2)));
}

// A featureless frame whose camera centre is (x, y, 0), stamped t.
Frame frame_at(long id, double x, double y, double t, std::shared_ptr<FrameCamera> cam) {
  Frame f;
  f.id = id;
  f.cam = cam;
  f.stamp_s = t;
  f.T_cam_world = Pose::Identity();
  f.T_cam_world.translation() = -Eigen::Vector3d(x, y, 0);
  return f;
}

// The path through every keyframe of a segment between two ids, by brute
// force over the keyframes (what plausible() walked before).
double brute_path(const Map& map, int map_id, int from_id, int to_id) {
  double m = 0;
  const KeyFrame* prev = nullptr;
  for (KeyFrame* k : map.all_keyframes()) {
    if (k->id < from_id || k->id > to_id || k->map_id != map_id) continue;
    if (prev) m += (k->resolved_T_cam_world().inverse().translation() - prev->resolved_T_cam_world().inverse().translation()).norm();
    prev = k;
  }
  return m;
}

// The bound on a loop's correction: max_drift of the path flown since the
// matched keyframe (culled keyframes included) plus the floor, read from the
// cumulative paths in O(1); it equals the walk over the keyframes.
TEST(LoopClosing, MaxCorrectionIsTheDriftAllowedOverThePathSinceTheMatch) {
  auto cam = test_camera();
  Map map;
  std::vector<KeyFrame*> kfs;
  // A square of side 2 m, one keyframe every 0.5 m, and back to the start.
  for (int i = 0; i <= 16; ++i) {
    const double s = 0.5 * i;
    const double x = s <= 2 ? s : s <= 4 ? 2 : s <= 6 ? 6 - s : 0;
    const double y = s <= 2 ? 0 : s <= 4 ? s - 2 : s <= 6 ? 2 : 8 - s;
    kfs.push_back(map.add_keyframe(frame_at(i, x, y, i, cam)));
  }
  map.cull_keyframe(kfs[5]);
  map.cull_keyframe(kfs[9]);
  const double drift = 0.05, floor_m = 0.05;
  EXPECT_NEAR(max_correction_m(map, *kfs[16], *kfs[0], drift, floor_m), drift * 8.0 + floor_m, 1e-12);
  for (int from : {0, 3, 7})
    EXPECT_NEAR(max_correction_m(map, *kfs[16], *kfs[from], drift, floor_m),
                drift * brute_path(map, 0, from, 16) + floor_m, 1e-12)
        << from;
  // A keyframe against a newer one: no path, the floor only.
  EXPECT_DOUBLE_EQ(max_correction_m(map, *kfs[2], *kfs[4], drift, floor_m), floor_m);
}

// A merge: the old segment's path from the match to its end, the new
// segment's from its origin, and the gap between them at the speed flown over
// the old segment's last keyframes.
TEST(LoopClosing, MaxCorrectionOfAMergeAllowsTheGapAtTheSpeedFlown) {
  auto cam = test_camera();
  Map map;
  std::vector<KeyFrame*> old_kfs, new_kfs;
  // Old segment: 12 keyframes 0.5 m and 1 s apart (0.5 m/s) along x.
  for (int i = 0; i < 12; ++i) old_kfs.push_back(map.add_keyframe(frame_at(i, 0.5 * i, 0, i, cam)));
  const int seg = map.start_new_map();
  // Lost for 4 s; the new segment starts somewhere else, 5 keyframes 0.2 m apart.
  for (int i = 0; i < 5; ++i) new_kfs.push_back(map.add_keyframe(frame_at(12 + i, 0.2 * i, 3, 15 + i, cam)));
  ASSERT_EQ(new_kfs[0]->map_id, seg);
  const double drift = 0.05, floor_m = 0.05;
  const double path_m = (5.5 - 0.5 * 3) + 0.8;  // old: from keyframe 3 to its end; new: its whole path
  const double gap_m = 0.5 * (15 - 11);         // the last 10 old keyframes flew 0.5 m/s
  EXPECT_NEAR(max_correction_m(map, *new_kfs[4], *old_kfs[3], drift, floor_m), drift * path_m + gap_m + floor_m, 1e-12);
  // The same from the brute-force walks.
  EXPECT_NEAR(brute_path(map, 0, 3, 16) + brute_path(map, seg, 0, 16), path_m, 1e-12);
}

}  // namespace
}  // namespace seamesh::tracking
