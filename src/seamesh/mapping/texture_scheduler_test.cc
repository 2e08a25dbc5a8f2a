#include "seamesh/mapping/texture_scheduler.h"

#include <gtest/gtest.h>

namespace seamesh {
namespace {

const PinholeCamera kCam(640, 480, 520, 520, 319.5, 239.5);

MappingOptions options(int texture_views, int window_frames) {
  MappingOptions o;
  o.texture_views = texture_views;
  o.window_frames = window_frames;
  o.texture_source = "both";
  o.atlas_page_px = 256;
  o.texel_density = 1.0;
  return o;
}

// A view of frame `seq` with the triangle at the same place in every frame.
TexView view(int seq, double score, double resolution) {
  TexView v;
  v.seq = seq;
  v.score = score;
  v.resolution = resolution;
  v.px = {Eigen::Vector2d(300, 200), Eigen::Vector2d(340, 200), Eigen::Vector2d(320, 240)};
  return v;
}

cv::Mat uniform(const cv::Vec3b& bgr) { return cv::Mat(480, 640, CV_8UC3, cv::Scalar(bgr[0], bgr[1], bgr[2])); }

// The page texel at the centroid of face `id`'s UVs.
cv::Vec3b texel_at_centroid(const TexturedMesh& m, int id) {
  const auto& uv = m.face_uvs[id];
  const Eigen::Vector2f c = (uv[0] + uv[1] + uv[2]) / 3.0f;
  const cv::Mat& page = m.pages.at(m.face_page[id]);
  return page.at<cv::Vec3b>(static_cast<int>(c.y() * page.rows), static_cast<int>(c.x() * page.cols));
}

// Plays frames 0..n-1, each of colour colours[k] (enhanced) and its
// inverse (raw), recording the view of face 0 given by `score_of`.
template <class ScoreOf>
void play(TextureScheduler* ts, int first, int n, const std::vector<cv::Vec3b>& colours, const ScoreOf& score_of) {
  for (int k = first; k < first + n; ++k) {
    ts->begin_frame(k, 1.0, 1.0);
    const double s = score_of(k);
    if (s > 0) ts->record_view(0, view(k, s, s));
    const cv::Vec3b c = colours[static_cast<size_t>(k) % colours.size()];
    ts->end_frame(uniform(c), uniform(cv::Vec3b(255 - c[0], 255 - c[1], 255 - c[2])));
  }
}

// Face 0 with its one-view patch laid from frame 0 (grey 50), seen with
// score 2 and then not in frame 1; frames cycle through kGreys.
const std::vector<cv::Vec3b> kGreys = {{50, 50, 50}, {90, 90, 90}, {130, 130, 130}};
void lay_one_patch(TextureScheduler* ts) {
  ts->add_face();
  play(ts, 0, 1, kGreys, [](int) { return 2.0; });
  play(ts, 1, 1, kGreys, [](int) { return 0.0; });
  ASSERT_EQ(ts->blended(0), 1);
}

TEST(TextureScheduler, OneViewTakesTheBestScoredFrame) {
  TextureScheduler ts(kCam, options(1, 3));
  ts.add_face();
  const std::vector<cv::Vec3b> colours = {{200, 0, 0}, {0, 200, 0}, {0, 0, 200}};
  // Frame 1 (green) has the best score.
  play(&ts, 0, 3, colours, [](int k) { return k == 1 ? 5.0 : 1.0 + k; });
  EXPECT_TRUE(ts.pending(0));
  EXPECT_EQ(ts.blended(0), 0);
  TexturedMesh m;
  ts.texture_mesh(TextureSource::kEnhanced, &m);
  ASSERT_EQ(m.face_uvs.size(), 1u);
  EXPECT_EQ(texel_at_centroid(m, 0), cv::Vec3b(0, 200, 0));
  // texture_mesh baked on a copy: the view is still pending.
  EXPECT_TRUE(ts.pending(0));
  TexturedMesh raw;
  ts.texture_mesh(TextureSource::kRaw, &raw);
  EXPECT_EQ(texel_at_centroid(raw, 0), cv::Vec3b(255, 55, 255));
}

TEST(TextureScheduler, AViewIsBakedWhenItsFrameLeavesTheWindow) {
  const int N = 3;
  TextureScheduler ts(kCam, options(1, N));
  ts.add_face();
  const std::vector<cv::Vec3b> colours = {{10, 20, 30}};
  play(&ts, 0, 1, colours, [](int) { return 2.0; });
  // Frame 0 stays in the store while N newer frames are not there yet.
  play(&ts, 1, N - 1, colours, [](int) { return 0.0; });
  EXPECT_TRUE(ts.pending(0));
  play(&ts, N, 1, colours, [](int) { return 0.0; });
  EXPECT_FALSE(ts.pending(0));
  EXPECT_EQ(ts.blended(0), 1);
  EXPECT_EQ(ts.stored_frames(), static_cast<size_t>(N));
  TexturedMesh m;
  ts.texture_mesh(TextureSource::kEnhanced, &m);
  EXPECT_EQ(texel_at_centroid(m, 0), cv::Vec3b(10, 20, 30));
}

TEST(TextureScheduler, SeveralViewsAreBlended) {
  MappingOptions o = options(2, 2);
  o.texture_blend_power = 0.0;  // equal weights
  TextureScheduler ts(kCam, o);
  ts.add_face();
  const std::vector<cv::Vec3b> colours = {{100, 100, 100}, {200, 50, 0}};
  play(&ts, 0, 2, colours, [](int) { return 1.0; });
  play(&ts, 2, 3, colours, [](int) { return 0.0; });
  EXPECT_FALSE(ts.pending(0));
  EXPECT_EQ(ts.blended(0), 2);
  TexturedMesh m;
  ts.texture_mesh(TextureSource::kEnhanced, &m);
  EXPECT_EQ(texel_at_centroid(m, 0), cv::Vec3b(150, 75, 50));
}

TEST(TextureScheduler, APatchStartsAgainOnlyForAClearlyBetterView) {
  TextureScheduler ts(kCam, options(1, 1));
  ASSERT_NO_FATAL_FAILURE(lay_one_patch(&ts));
  // Better, but not by kRebakeGain: the patch stays.
  play(&ts, 2, 1, kGreys, [](int) { return 2.0 * TextureScheduler::kRebakeGain * 0.99; });
  EXPECT_FALSE(ts.pending(0));
  EXPECT_EQ(ts.blended(0), 1);
  // Clearly better: the patch starts again from that view.
  play(&ts, 3, 1, kGreys, [](int) { return 2.0 * TextureScheduler::kRebakeGain * 1.01; });
  EXPECT_TRUE(ts.pending(0));
  EXPECT_EQ(ts.blended(0), 0);
  play(&ts, 4, 2, kGreys, [](int) { return 0.0; });
  TexturedMesh m;
  ts.texture_mesh(TextureSource::kEnhanced, &m);
  EXPECT_EQ(texel_at_centroid(m, 0), cv::Vec3b(50, 50, 50));  // frame 3's colour
}

// A face whose vertices a revisit moved restarts its patch at its next
// view, even a worse one (the old patch no longer fits the geometry), and
// only at that one.
TEST(TextureScheduler, AMovedFaceRestartsAtItsNextView) {
  TextureScheduler ts(kCam, options(1, 1));
  ASSERT_NO_FATAL_FAILURE(lay_one_patch(&ts));
  ts.restart_at_next_view(0);
  // No view in frame 3: the old patch stays.
  play(&ts, 3, 1, kGreys, [](int) { return 0.0; });
  EXPECT_EQ(ts.blended(0), 1);
  // Half the score: the patch starts again from that view all the same.
  play(&ts, 4, 1, kGreys, [](int) { return 1.0; });
  EXPECT_TRUE(ts.pending(0));
  EXPECT_EQ(ts.blended(0), 0);
  play(&ts, 5, 2, kGreys, [](int) { return 0.0; });
  ASSERT_EQ(ts.blended(0), 1);
  // Once: the next worse view leaves the new patch alone.
  play(&ts, 7, 1, kGreys, [](int) { return 0.5; });
  EXPECT_FALSE(ts.pending(0));
  TexturedMesh m;
  ts.texture_mesh(TextureSource::kEnhanced, &m);
  EXPECT_EQ(texel_at_centroid(m, 0), cv::Vec3b(90, 90, 90));  // frame 4's colour
}

// A face re-textured from a clearly better view leaves its first patch
// dead. With Mapping.atlas_fill_gutters the page's unused texels (the dead
// patch, the gaps, the empty rows) take the live patch's colour; without,
// the dead patch stays and the rest is black. The live patch is the same.
TEST(TextureScheduler, UnusedAtlasTexelsAreFilledFromTheLivePatches) {
  for (const bool fill : {false, true}) {
    SCOPED_TRACE(fill ? "filled" : "black");
    MappingOptions o = options(1, 1);
    o.atlas_fill_gutters = fill;
    TextureScheduler ts(kCam, o);
    ts.add_face();
    const std::vector<cv::Vec3b> colours = {{200, 30, 30}, {90, 90, 90}, {130, 130, 130}, {20, 180, 60}};
    play(&ts, 0, 1, colours, [](int) { return 2.0; });
    play(&ts, 1, 1, colours, [](int) { return 0.0; });
    TexturedMesh first;
    ts.texture_mesh(TextureSource::kEnhanced, &first);
    ASSERT_EQ(texel_at_centroid(first, 0), cv::Vec3b(200, 30, 30));
    play(&ts, 2, 1, colours, [](int) { return 0.0; });
    play(&ts, 3, 1, colours, [](int) { return 2.0 * TextureScheduler::kRebakeGain * 1.01; });
    play(&ts, 4, 2, colours, [](int) { return 0.0; });
    TexturedMesh m;
    ts.texture_mesh(TextureSource::kEnhanced, &m);
    ASSERT_EQ(m.pages.size(), 1u);
    EXPECT_EQ(texel_at_centroid(m, 0), cv::Vec3b(20, 180, 60));
    // Where the first patch was, and a texel far from both patches.
    const auto& uv = first.face_uvs[0];
    const Eigen::Vector2f c = (uv[0] + uv[1] + uv[2]) / 3.0f;
    const cv::Mat& page = m.pages[0];
    const cv::Vec3b at_dead = page.at<cv::Vec3b>(static_cast<int>(c.y() * page.rows), static_cast<int>(c.x() * page.cols));
    const cv::Vec3b far = page.at<cv::Vec3b>(page.rows - 1, page.cols - 1);
    if (fill) {
      EXPECT_EQ(at_dead, cv::Vec3b(20, 180, 60));
      EXPECT_EQ(far, cv::Vec3b(20, 180, 60));
    } else {
      EXPECT_EQ(at_dead, cv::Vec3b(200, 30, 30));
      EXPECT_EQ(far, cv::Vec3b(0, 0, 0));
    }
  }
}

TEST(TextureScheduler, StoreStaysBoundedWhenBakesAreSlow) {
  MappingOptions o = options(1, 2);
  o.bake_texels_per_frame = 1;  // one face per frame
  TextureScheduler ts(kCam, o);
  const int faces = 50;
  for (int i = 0; i < faces; ++i) ts.add_face();
  for (int k = 0; k < 30; ++k) {
    ts.begin_frame(k, 1.0, 1.0);
    for (int i = 0; i < faces; ++i) ts.record_view(i, view(k, 1.0 + k, 1.0 + k));
    ts.end_frame(uniform({1, 2, 3}), uniform({4, 5, 6}));
    EXPECT_LE(ts.stored_frames(), static_cast<size_t>(o.window_frames + TextureScheduler::kMaxLeaving));
  }
}

}  // namespace
}  // namespace seamesh
