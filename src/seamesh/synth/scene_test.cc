#include "seamesh/synth/scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <set>

#include "seamesh/render/rasterizer.h"

namespace seamesh::synth {
namespace {

SynthOptions small_options() {
  SynthOptions o;
  o.frames = 60;
  o.width = 320;
  o.height = 240;
  o.fx = o.fy = 262.5;
  o.rocks = 8;
  o.markers = 4;
  o.pebbles_per_m2 = 30;
  o.seabed_cell_m = 0.1;
  o.texel_m = 0.01;
  return o;
}

struct Built {
  SynthOptions o = small_options();
  SeabedRelief relief{o.relief_m, 11};
  CameraPath path{o, [r = relief](double x, double y) { return r.height_lowpass(x, y); }};
  SynthScene scene = build_scene(o, path, relief);
};

TEST(Scene, MeshIsConsistentAndCoversTheViews) {
  const Built b;
  const SynthScene& s = b.scene;
  ASSERT_TRUE(s.mesh.has_texture());
  EXPECT_NO_THROW(MeshRenderer{s.mesh});
  EXPECT_EQ(s.mesh.faces.size(), s.seabed_faces + s.rock_faces + s.marker_faces);
  EXPECT_GT(s.rock_faces, 0u);
  EXPECT_EQ(s.markers.size(), 4u);
  // The seabed faces point up (counter-clockwise seen from above).
  for (size_t f = 0; f < s.seabed_faces; f += 97) {
    const auto& t = s.mesh.faces[f];
    const Eigen::Vector3f n = (s.mesh.positions[t[1]] - s.mesh.positions[t[0]])
                                  .cross(s.mesh.positions[t[2]] - s.mesh.positions[t[0]]);
    EXPECT_GT(n.z(), 0) << "face " << f;
  }
  // Every view sees the seabed over the whole image (no open water below the horizon).
  const MeshRenderer r(s.mesh);
  for (int i : {0, 30, 59}) {
    const RenderResult res = r.render(b.o.camera(), b.path.T_world_cam(i / b.o.fps));
    EXPECT_EQ(cv::countNonZero(res.mask), b.o.width * b.o.height) << "frame " << i;
  }
}

TEST(Scene, MarkersCarryDistinctReadableLabels) {
  const Built b;
  std::set<std::string> labels;
  const MeshRenderer r(b.scene.mesh);
  for (const SynthMarker& m : b.scene.markers) {
    EXPECT_EQ(m.label.size(), 2u);
    EXPECT_TRUE(std::isalpha((unsigned char)m.label[0]) && std::isdigit((unsigned char)m.label[1])) << m.label;
    EXPECT_EQ(m.code.size(), 3u);
    labels.insert(m.label);
    // The top face sits on (not under) the seabed.
    const Eigen::Vector3d c = m.top_center_world;
    EXPECT_GT(c.z(), b.relief.height(c.x(), c.y()) + 0.01) << m.label;
    // Look straight down at the printed face from 1 m: the centre shows the
    // marker, and the face holds black text on a bright ground.
    const Eigen::Vector3d z = -m.top_normal_world, x = m.text_right_world;
    Pose T = Pose::Identity();
    T.linear().col(0) = x;
    T.linear().col(1) = z.cross(x);
    T.linear().col(2) = z;
    T.translation() = c - 1.0 * z;
    const PinholeCamera cam(200, 200, 150, 150, 99.5, 99.5);
    const RenderResult res = r.render(cam, T);
    const int f = res.face_id.at<int>(100, 100);
    EXPECT_GE(f, (int)(b.scene.seabed_faces)) << m.label << " not visible from above";
    EXPECT_NEAR(res.depth_m.at<float>(100, 100), 1.0f, 1e-3f);
    // The label's strokes fill part of the face's centre: count dark and bright pixels.
    const int half_w = (int)(0.35 * m.top_width_m * 150), half_h = (int)(0.25 * m.top_height_m * 150);
    cv::Mat grey;
    cv::cvtColor(res.color(cv::Rect(100 - half_w, 100 - half_h, 2 * half_w, 2 * half_h)), grey, cv::COLOR_BGR2GRAY);
    const double dark = cv::countNonZero(grey < 60) / (double)grey.total();
    const double bright = cv::countNonZero(grey > 120) / (double)grey.total();
    EXPECT_GT(dark, 0.08) << m.label;
    EXPECT_LT(dark, 0.6) << m.label;
    EXPECT_GT(bright, 0.3) << m.label;
  }
  EXPECT_EQ(labels.size(), b.scene.markers.size());
}

TEST(Scene, DeterministicInSeed) {
  const Built a, a2;
  ASSERT_EQ(a.scene.mesh.positions.size(), a2.scene.mesh.positions.size());
  EXPECT_EQ(0, std::memcmp(a.scene.mesh.positions.data(), a2.scene.mesh.positions.data(),
                           a.scene.mesh.positions.size() * sizeof(Eigen::Vector3f)));
  ASSERT_EQ(a.scene.mesh.pages.size(), a2.scene.mesh.pages.size());
  for (size_t p = 0; p < a.scene.mesh.pages.size(); ++p)
    EXPECT_EQ(cv::norm(a.scene.mesh.pages[p], a2.scene.mesh.pages[p], cv::NORM_INF), 0) << "page " << p;
  SynthOptions o = small_options();
  o.seed = 99;
  const SeabedRelief relief(o.relief_m, 12);
  const CameraPath path(o, [&](double x, double y) { return relief.height_lowpass(x, y); });
  const SynthScene other = build_scene(o, path, relief);
  EXPECT_GT(cv::norm(a.scene.mesh.pages[0](cv::Rect(0, 0, 64, 64)), other.mesh.pages[0](cv::Rect(0, 0, 64, 64)),
                     cv::NORM_L1),
            0);
}

// The page colour under world point (x, y) of the seabed page (see build_seabed's uv rule).
cv::Vec3b page_at(const SynthScene& s, double x, double y) {
  const cv::Mat& page = s.mesh.pages[0];
  const int u = std::clamp((int)((x - s.extent.x0) / s.extent.width() * page.cols), 0, page.cols - 1);
  const int v = std::clamp((int)((s.extent.y1 - y) / s.extent.depth() * page.rows), 0, page.rows - 1);
  return page.at<cv::Vec3b>(v, u);
}

// Mean absolute difference of the page between points a whole tile apart,
// over a grid of samples in the middle of the seabed.
double tile_shift_difference(const SynthScene& s, double shift_x, double shift_y) {
  double sum = 0;
  int n = 0;
  const double cx = 0.5 * (s.extent.x0 + s.extent.x1), cy = 0.5 * (s.extent.y0 + s.extent.y1);
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) {
      const double x = cx - 1.5 + 0.0731 * i, y = cy - 1.5 + 0.0689 * j;
      const cv::Vec3b a = page_at(s, x, y), b = page_at(s, x + shift_x, y + shift_y);
      for (int c = 0; c < 3; ++c) sum += std::abs((int)a[c] - (int)b[c]);
      n += 3;
    }
  return sum / n;
}

TEST(Scene, UniformSeabedRepeatsOneTileAndHasNoProps) {
  SynthOptions o = small_options();
  o.seabed = "uniform";
  o.seabed_tile_m = 0.8;
  const SeabedRelief relief(o.relief_m, 11, o.seabed_tile_m);
  const CameraPath path(o, [&](double x, double y) { return relief.height_lowpass(x, y); });
  const SynthScene s = build_scene(o, path, relief);
  EXPECT_EQ(s.rock_faces, 0u);
  EXPECT_EQ(s.marker_faces, 0u);
  EXPECT_TRUE(s.markers.empty());
  EXPECT_EQ(s.mesh.faces.size(), s.seabed_faces);
  // The relief repeats with the tile, and the vehicle flies level over it.
  for (double x : {-1.3, 0.2, 2.9})
    for (double y : {-0.7, 0.45}) {
      EXPECT_NEAR(relief.height(x, y), relief.height(x + 0.8, y), 1e-9);
      EXPECT_NEAR(relief.height(x, y), relief.height(x, y - 1.6), 1e-9);
      EXPECT_EQ(relief.height_lowpass(x, y), 0.0);
    }
  EXPECT_GT(std::abs(relief.height(0.2, 0.2)), 0.01);  // not flat
  // The texture repeats: one tile away it is (nearly: texel rounding and the
  // relief shading's interpolation) the same, while half a tile away it is not.
  const double same = tile_shift_difference(s, 0.8, 0.0), same_y = tile_shift_difference(s, 0.0, 1.6);
  const double other = tile_shift_difference(s, 0.4, 0.0);
  EXPECT_LT(same, 4.0);
  EXPECT_LT(same_y, 4.0);
  EXPECT_GT(other, 2.0 * same + 2.0) << "same " << same << ", half a tile " << other;
  // The natural seabed does not repeat at that distance.
  const Built natural;
  EXPECT_GT(tile_shift_difference(natural.scene, 0.8, 0.0), 2.0 * same + 2.0);
}

TEST(Scene, UniformSeabedIsDeterministicInTheSeed) {
  SynthOptions o = small_options();
  o.seabed = "uniform";
  const SeabedRelief relief(o.relief_m, 11, o.seabed_tile_m);
  const CameraPath path(o, [&](double x, double y) { return relief.height_lowpass(x, y); });
  const SynthScene a = build_scene(o, path, relief), b = build_scene(o, path, relief);
  EXPECT_EQ(cv::norm(a.mesh.pages[0], b.mesh.pages[0], cv::NORM_INF), 0.0);
  o.seed = 2;
  const SynthScene c = build_scene(o, path, relief);
  EXPECT_GT(cv::norm(a.mesh.pages[0], c.mesh.pages[0], cv::NORM_L1), 0.0);
}

}  // namespace
}  // namespace seamesh::synth
