#include "seamesh/synth/camera_path.h"

#include <gtest/gtest.h>

#include "seamesh/core/error.h"
#include "seamesh/synth/seabed.h"

namespace seamesh::synth {
namespace {

struct PathCase {
  std::string path;
  int frames;
};

class CameraPathTest : public ::testing::TestWithParam<PathCase> {};

TEST_P(CameraPathTest, SmoothAtAltitudeLookingForwardDown) {
  SynthOptions o;
  o.path = GetParam().path;
  o.frames = GetParam().frames;
  const SeabedRelief relief(o.relief_m, 3);
  const CameraPath path(o, [&](double x, double y) { return relief.height_lowpass(x, y); });
  double max_step = 0, max_rot_deg = 0;
  Pose prev = path.T_world_cam(0);
  for (int i = 0; i < o.frames; ++i) {
    const Pose T = path.T_world_cam(i / o.fps);
    ASSERT_TRUE(T.matrix().allFinite());
    const Eigen::Matrix3d R = T.linear();
    ASSERT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0, 1e-9);
    ASSERT_NEAR(R.determinant(), 1.0, 1e-9);
    const Eigen::Vector3d c = T.translation();
    const double alt = c.z() - relief.height(c.x(), c.y());
    EXPECT_NEAR(alt, o.altitude_m, 0.4) << "frame " << i;
    // Optical axis tilted down by pitch_deg, give or take the wobble.
    const double down_deg = std::asin(-R.col(2).z()) * 180 / M_PI;
    EXPECT_NEAR(down_deg, o.pitch_deg, 2 * o.wobble_deg + 1e-6);
    if (i > 0) {
      max_step = std::max(max_step, (c - prev.translation()).norm());
      max_rot_deg = std::max(max_rot_deg, rotation_angle_rad(prev.linear().transpose() * R) * 180 / M_PI);
    }
    prev = T;
  }
  // 0.5 m/s at 30 fps is 1.7 cm per frame; the loop's ellipse and the
  // terrain following add a little. Rotation below 2.5 deg per frame.
  EXPECT_LT(max_step, 0.03);
  EXPECT_GT(max_step, 0.01);
  EXPECT_LT(max_rot_deg, 2.5);
}

INSTANTIATE_TEST_SUITE_P(Paths, CameraPathTest,
                         ::testing::Values(PathCase{"loop", 300}, PathCase{"lawnmower", 900}, PathCase{"line", 150},
                                           PathCase{"survey", 2400}),
                         [](const auto& info) { return info.param.path; });

TEST(CameraPath, LoopRevisitsItsStart) {
  SynthOptions o;  // 300 frames, 1.15 laps
  const CameraPath path(o, [](double, double) { return 0.0; });
  // One lap takes duration / laps: the vehicle is back where it started,
  // heading the same way.
  const double lap_s = o.duration_s() / o.loop_laps;
  double x0, y0, h0, x1, y1, h1;
  path.planar(0, x0, y0, h0);
  path.planar(o.speed_mps * lap_s, x1, y1, h1);
  EXPECT_NEAR(x1, x0, 1e-6);
  EXPECT_NEAR(y1, y0, 1e-6);
  EXPECT_NEAR(std::remainder(h1 - h0, 2 * M_PI), 0, 1e-6);
  // Halfway round it is far away (the loop is not degenerate).
  double xm, ym, hm;
  path.planar(o.speed_mps * lap_s / 2, xm, ym, hm);
  EXPECT_GT(std::hypot(xm - x0, ym - y0), 1.0);
}

TEST(CameraPath, LawnmowerTooShortIsASettingsError) {
  SynthOptions o;
  o.path = "lawnmower";
  o.frames = 100;  // 1.7 m of path cannot hold 3 tracks and 2 turns
  EXPECT_THROW(CameraPath(o, [](double, double) { return 0.0; }), SettingsError);
}

// The survey flies K lawnmowers over one area: every point of the area is
// within half a track spacing of each pass's tracks, the passes follow one
// another, and the path is continuous in position and heading.
TEST(CameraPath, SurveyCoversTheAreaOncePerPassContinuously) {
  SynthOptions o;
  o.path = "survey";
  o.survey_passes = 4;
  o.frames = 3600;
  const CameraPath path(o, [](double, double) { return 0.0; });
  const CameraPath::Tracks tracks = CameraPath::tracks(o);
  ASSERT_EQ(tracks.y.size(), 3u + 2u + 3u + 2u);
  const double sp = o.lawnmower_spacing_m, track = path.track_length_m();
  ASSERT_GT(track, 1.0);
  const double ds = 0.002;
  std::vector<std::vector<Eigen::Vector2d>> by_pass(static_cast<size_t>(o.survey_passes));
  double px = 0, py = 0, ph = 0;
  path.planar(0, px, py, ph);
  int prev_pass = 0;
  for (double s = 0; s <= path.length_m(); s += ds) {
    double x, y, h;
    path.planar(s, x, y, h);
    ASSERT_LE(std::hypot(x - px, y - py), ds * (1 + 1e-6)) << "jump at s = " << s;
    // The tightest turn (between passes) has radius sp / 4.
    ASSERT_LE(std::abs(std::remainder(h - ph, 2 * M_PI)), ds / (sp / 4) * (1 + 1e-6)) << "heading jump at s = " << s;
    const int p = path.pass_at(s);
    ASSERT_TRUE(p == prev_pass || p == prev_pass + 1) << "pass " << p << " after " << prev_pass << " at s = " << s;
    prev_pass = p;
    by_pass[static_cast<size_t>(p)].emplace_back(x, y);
    px = x, py = y, ph = h;
  }
  EXPECT_EQ(prev_pass, o.survey_passes - 1);
  const double y_max = (o.lawnmower_tracks - 1) * sp;
  for (size_t p = 0; p < by_pass.size(); ++p) {
    ASSERT_FALSE(by_pass[p].empty());
    for (double gx = 0; gx <= track; gx += 0.25)
      for (double gy = 0; gy <= y_max; gy += 0.25) {
        double best = 1e9;
        for (const auto& q : by_pass[p]) best = std::min(best, std::hypot(q.x() - gx, q.y() - gy));
        ASSERT_LE(best, 0.5 * sp + 0.01) << "pass " << p << " misses (" << gx << ", " << gy << ")";
      }
  }
}

TEST(CameraPath, SurveyNeedsTwoTracks) {
  SynthOptions o;
  o.path = "survey";
  o.lawnmower_tracks = 1;
  EXPECT_THROW(o.check(), SettingsError);
}

TEST(CameraPath, DeterministicInSeed) {
  SynthOptions a, b;
  b.seed = 2;
  auto flat = [](double, double) { return 0.0; };
  const CameraPath pa(a, flat), pa2(a, flat), pb(b, flat);
  EXPECT_TRUE(pa.T_world_cam(3.3).isApprox(pa2.T_world_cam(3.3), 0));
  EXPECT_FALSE(pa.T_world_cam(3.3).isApprox(pb.T_world_cam(3.3), 1e-9));  // different wobble phases
}

}  // namespace
}  // namespace seamesh::synth
