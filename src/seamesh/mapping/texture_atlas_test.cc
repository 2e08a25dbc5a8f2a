#include "seamesh/mapping/texture_atlas.h"

#include <gtest/gtest.h>

#include <random>

#include "seamesh/mapping/synthetic_plane_test_util.h"

namespace seamesh {
namespace {

TEST(TextureAtlas, PackerNeverOverlapsAndOpensPages) {
  AtlasPacker pk(256);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> d(3, 60);
  std::vector<std::pair<AtlasPacker::Slot, cv::Size>> placed;
  for (int i = 0; i < 400; ++i) {
    const cv::Size s(d(rng), d(rng));
    const auto slot = pk.allocate(s.width, s.height);
    ASSERT_LE(slot.x + s.width, 256);
    ASSERT_LE(slot.y + s.height, 256);
    for (const auto& [o, os] : placed) {
      if (o.page != slot.page) continue;
      const cv::Rect a(slot.x, slot.y, s.width, s.height), b(o.x, o.y, os.width, os.height);
      ASSERT_TRUE((a & b).empty()) << "patches overlap";
    }
    placed.emplace_back(slot, s);
  }
  EXPECT_GT(pk.num_pages(), 1);
}

TEST(TextureAtlas, PatchUvSamplesTheUndistortedImage) {
  // A distorted camera: the patch texel at a UV must show what the ideal
  // pinhole sees at that undistorted pixel.
  const PinholeCamera cam = testutil::tum_fr1_camera();
  const auto f = testutil::render_plane(cam, Pose::Identity(), 1.2);
  const std::array<Eigen::Vector2d, 3> px{{{150.3, 120.7}, {190.2, 131.0}, {160.0, 170.4}}};
  const double density = 1.0;
  const PatchRect r = patch_rect(px, density, 2);
  AtlasPacker pk(128);
  pk.allocate(17, 9);  // not at the origin
  const auto slot = pk.allocate(r.w, r.h);
  cv::Mat page(128, 128, CV_8UC3, cv::Scalar::all(0));
  sample_patch(f.color, cam, r, density, page(cv::Rect(slot.x, slot.y, r.w, r.h)));
  for (double a : {0.2, 0.33, 0.5})
    for (double b : {0.1, 0.3}) {
      const Eigen::Vector2d q = px[0] + a * (px[1] - px[0]) + b * (px[2] - px[0]);
      const Eigen::Vector2f uv = patch_uv(slot, r, density, 128, q);
      // Nearest texel of the UV (GL convention: texel centres at (i + 0.5) / size).
      const int tx = static_cast<int>(std::lround(uv.x() * 128 - 0.5));
      const int ty = static_cast<int>(std::lround(uv.y() * 128 - 0.5));
      // What the plane shows at undistorted pixel q (ray through q hits z = 1.2).
      const Eigen::Vector3d p = cam.unproject_undistorted(q, 1.2);
      const cv::Vec3b want = testutil::plane_texture(p.x(), p.y());
      const cv::Vec3b got = page.at<cv::Vec3b>(ty, tx);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], 14) << "channel " << c;
    }
}

}  // namespace
}  // namespace seamesh
