#include "seamesh/mapping/texture_atlas.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <cmath>
#include <limits>
#include <random>

#include "seamesh/core/error.h"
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

// A page of noisy patches on black: the fill keeps every patch texel,
// leaves no texel outside black, continues the patches' colours (a gutter
// texel next to a patch is close to it), and the filled page encodes to
// fewer JPEG bytes than the black one.
TEST(TextureAtlas, FillGuttersKeepsPatchesAndContinuesTheirColours) {
  cv::Mat page(256, 256, CV_8UC3, cv::Scalar::all(0));
  std::mt19937 rng(5);
  std::vector<cv::Rect> patches;
  for (int k = 0; k < 12; ++k) {
    const cv::Rect r(20 * (k % 4) * 3 + 3, 60 * (k / 4) + 5, 30 + k, 25 + 2 * k);
    const cv::Scalar base(40 + 15 * k, 200 - 10 * k, 90 + 7 * k);
    cv::Mat noise(r.size(), CV_8UC3);
    cv::randn(noise, cv::Scalar::all(0), cv::Scalar::all(12));
    page(r).setTo(base);
    page(r) += noise;
    patches.push_back(r);
  }
  const cv::Mat before = page.clone();
  std::vector<uchar> black_jpeg, filled_jpeg;
  cv::imencode(".jpg", page, black_jpeg, {cv::IMWRITE_JPEG_QUALITY, 80});
  fill_gutters(page, patches);
  cv::Mat inside(page.size(), CV_8U, cv::Scalar(0));
  for (const cv::Rect& r : patches) inside(r).setTo(255);
  for (int y = 0; y < page.rows; ++y)
    for (int x = 0; x < page.cols; ++x) {
      const cv::Vec3b a = page.at<cv::Vec3b>(y, x), b = before.at<cv::Vec3b>(y, x);
      if (inside.at<uchar>(y, x)) {
        ASSERT_EQ(a, b) << "patch texel (" << x << ", " << y << ") changed";
      } else {
        ASSERT_GT(a[0] + a[1] + a[2], 60) << "gutter texel (" << x << ", " << y << ") left dark";
      }
    }
  // Just right of each patch: within 25 grey levels of the patch's mean.
  for (const cv::Rect& r : patches) {
    if (r.br().x >= page.cols || inside.at<uchar>(r.y + r.height / 2, r.br().x)) continue;
    const cv::Scalar mean = cv::mean(before(r));
    const cv::Vec3b g = page.at<cv::Vec3b>(r.y + r.height / 2, r.br().x);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(g[c], mean[c], 25) << "beside patch at " << r.x << ", " << r.y;
  }
  cv::imencode(".jpg", page, filled_jpeg, {cv::IMWRITE_JPEG_QUALITY, 80});
  EXPECT_LT(filled_jpeg.size(), black_jpeg.size());
  // No patch: nothing to continue, the page is left alone.
  cv::Mat empty(32, 32, CV_8UC3, cv::Scalar(1, 2, 3));
  const cv::Mat empty_before = empty.clone();
  fill_gutters(empty, {});
  EXPECT_EQ(cv::norm(empty, empty_before, cv::NORM_INF), 0.0);
  cv::Mat grey(8, 8, CV_8UC1);
  EXPECT_THROW(fill_gutters(grey, {cv::Rect(0, 0, 2, 2)}), Error);
  // A page wider than 2048 (coarser blocks): still every gutter filled, the
  // patch (and a patch half outside the page) kept.
  cv::Mat wide(24, 3000, CV_8UC3, cv::Scalar::all(0));
  wide(cv::Rect(2900, 4, 50, 10)).setTo(cv::Scalar(10, 120, 230));
  wide(cv::Rect(0, 0, 7, 24)).setTo(cv::Scalar(200, 100, 50));
  fill_gutters(wide, {cv::Rect(2900, 4, 50, 10), cv::Rect(-5, 0, 12, 24)});
  EXPECT_EQ(wide.at<cv::Vec3b>(8, 2920), cv::Vec3b(10, 120, 230));
  EXPECT_EQ(wide.at<cv::Vec3b>(8, 3), cv::Vec3b(200, 100, 50));
  cv::Mat dark;
  cv::inRange(wide, cv::Scalar::all(0), cv::Scalar::all(5), dark);
  EXPECT_EQ(cv::countNonZero(dark), 0);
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

// A triangle of the plane z = 1.2 seen by two cameras 4 cm apart, each
// image with its own noise: the texels of one patch laid out on view A.
struct TwoViews {
  PinholeCamera cam = testutil::tum_fr1_camera();
  Pose T_a = Pose::Identity(), T_b = testutil::translation(0.04, 0.01, 0.0);
  testutil::PlaneFrame fa, fb;
  std::array<Eigen::Vector2d, 3> px_a, px_b;
  PatchRect rect;
  std::vector<Eigen::Vector3d> points;  // the world point of every texel inside the triangle
  std::vector<cv::Point> texels;
  TwoViews(double noise_sigma) {
    fa = testutil::render_plane(cam, T_a, 1.2);
    fb = testutil::render_plane(cam, T_b, 1.2);
    // Noise in blocks of 4x4 pixels, so bilinear sampling does not average it away.
    cv::Mat na4(fa.color.rows / 4, fa.color.cols / 4, CV_16SC3), nb4 = na4.clone(), na, nb;
    cv::theRNG().state = 7;
    cv::randn(na4, 0, noise_sigma);
    cv::randn(nb4, 0, noise_sigma);
    cv::resize(na4, na, fa.color.size(), 0, 0, cv::INTER_NEAREST);
    cv::resize(nb4, nb, fb.color.size(), 0, 0, cv::INTER_NEAREST);
    cv::Mat a16, b16;
    fa.color.convertTo(a16, CV_16SC3);
    fb.color.convertTo(b16, CV_16SC3);
    cv::Mat(a16 + na).convertTo(fa.color, CV_8UC3);
    cv::Mat(b16 + nb).convertTo(fb.color, CV_8UC3);
    const std::array<Eigen::Vector3d, 3> p_world{{{-0.10, -0.05, 1.2}, {0.02, -0.07, 1.2}, {-0.04, 0.06, 1.2}}};
    for (int k = 0; k < 3; ++k) {
      px_a[k] = cam.project_undistorted(T_a.inverse() * p_world[k]);
      px_b[k] = cam.project_undistorted(T_b.inverse() * p_world[k]);
    }
    rect = patch_rect(px_a, 1.0, 2);
    for (int j = 0; j < rect.h; ++j)
      for (int i = 0; i < rect.w; ++i) {
        const Eigen::Vector2d q(rect.x0 + i, rect.y0 + j);
        // Inside the triangle, 2 px in from its edges.
        const Eigen::Vector2d c = (px_a[0] + px_a[1] + px_a[2]) / 3.0;
        const Eigen::Vector2d e = c + (q - c) * 1.15;
        Eigen::Matrix2d S;
        S << px_a[1] - px_a[0], px_a[2] - px_a[0];
        const Eigen::Vector2d bc = S.inverse() * (e - px_a[0]);
        if (bc.x() < 0 || bc.y() < 0 || bc.x() + bc.y() > 1) continue;
        points.push_back(T_a * cam.unproject_undistorted(q, 1.2));
        texels.emplace_back(i, j);
      }
  }
  // RMS error of a patch against the plane's texture, over the inner texels.
  double rms(const cv::Mat& patch) const {
    double se = 0;
    for (size_t k = 0; k < texels.size(); ++k) {
      const cv::Vec3b want = testutil::plane_texture(points[k].x(), points[k].y());
      const cv::Vec3b got = patch.at<cv::Vec3b>(texels[k]);
      for (int c = 0; c < 3; ++c) se += (double(got[c]) - want[c]) * (double(got[c]) - want[c]);
    }
    return std::sqrt(se / (3.0 * texels.size()));
  }
};

TEST(TextureAtlas, BlendingTwoNoisyViewsBeatsEither) {
  const TwoViews t(12.0);
  ASSERT_GT(t.texels.size(), 500u);
  cv::Mat a(t.rect.h, t.rect.w, CV_8UC3), b = a.clone(), ab = a.clone();
  blend_patch({{&t.fa.color, t.px_a, 1.0}}, t.px_a, 0.0, 2, t.cam, t.rect, 1.0, a);
  blend_patch({{&t.fb.color, t.px_b, 1.0}}, t.px_a, 0.0, 2, t.cam, t.rect, 1.0, b);
  blend_patch({{&t.fa.color, t.px_a, 1.0}, {&t.fb.color, t.px_b, 1.0}}, t.px_a, 0.0, 2, t.cam, t.rect, 1.0, ab);
  const double ea = t.rms(a), eb = t.rms(b), eab = t.rms(ab);
  // Each view alone: the noise, less what bilinear sampling averages out.
  EXPECT_GT(ea, 6.0);
  EXPECT_GT(eb, 6.0);
  // Two independent errors averaged: sqrt(ea^2 + eb^2) / 2, below either.
  EXPECT_LT(eab, 0.85 * std::min(ea, eb)) << ea << " " << eb;
  EXPECT_LT(eab, 1.1 * std::hypot(ea, eb) / 2) << ea << " " << eb;
  // Without noise, view B carried onto view A's layout shows the same surface.
  const TwoViews clean(0.0);
  cv::Mat cb(clean.rect.h, clean.rect.w, CV_8UC3);
  blend_patch({{&clean.fb.color, clean.px_b, 1.0}}, clean.px_a, 0.0, 2, clean.cam, clean.rect, 1.0, cb);
  EXPECT_LT(clean.rms(cb), 3.0);
}

TEST(TextureAtlas, BlendingIntoAPatchIsARunningWeightedMean) {
  const TwoViews t(12.0);
  cv::Mat both(t.rect.h, t.rect.w, CV_8UC3), inc = both.clone();
  blend_patch({{&t.fa.color, t.px_a, 3.0}, {&t.fb.color, t.px_b, 1.0}}, t.px_a, 0.0, 2, t.cam, t.rect, 1.0, both);
  blend_patch({{&t.fa.color, t.px_a, 3.0}}, t.px_a, 0.0, 2, t.cam, t.rect, 1.0, inc);
  blend_patch({{&t.fb.color, t.px_b, 1.0}}, t.px_a, 3.0, 2, t.cam, t.rect, 1.0, inc);
  cv::Mat d;
  cv::absdiff(both, inc, d);
  double maxd = 0;
  cv::minMaxLoc(d.reshape(1), nullptr, &maxd);
  EXPECT_LE(maxd, 1.0) << "one blend of both views vs. view B blended into view A's patch";
  // The weights count: 3:1 towards view A.
  cv::Mat a(t.rect.h, t.rect.w, CV_8UC3), b = a.clone();
  blend_patch({{&t.fa.color, t.px_a, 1.0}}, t.px_a, 0.0, 2, t.cam, t.rect, 1.0, a);
  blend_patch({{&t.fb.color, t.px_b, 1.0}}, t.px_a, 0.0, 2, t.cam, t.rect, 1.0, b);
  EXPECT_LT(cv::norm(both, a, cv::NORM_L2), cv::norm(both, b, cv::NORM_L2));
}

TEST(TextureAtlas, ViewGainScalesItsColours) {
  // A frame taken at 0.8x exposure, given gain 1.25, textures as the true one.
  const TwoViews t(0.0);
  cv::Mat dark;
  t.fa.color.convertTo(dark, CV_8UC3, 0.8);
  cv::Mat plain(t.rect.h, t.rect.w, CV_8UC3), comp = plain.clone();
  blend_patch({{&dark, t.px_a, 1.0}}, t.px_a, 0.0, 2, t.cam, t.rect, 1.0, plain);
  blend_patch({{&dark, t.px_a, 1.0, 1.25}}, t.px_a, 0.0, 2, t.cam, t.rect, 1.0, comp);
  EXPECT_GT(t.rms(plain), 10.0);
  EXPECT_LT(t.rms(comp), 3.0);
}

// Float bilinear sample of a BGR8 image (the reference of the fixed-point kernel).
cv::Vec3f bilinear_reference(const cv::Mat& img, float x, float y) {
  const int x0 = std::min(static_cast<int>(x), img.cols - 2), y0 = std::min(static_cast<int>(y), img.rows - 2);
  const float ax = x - x0, ay = y - y0;
  cv::Vec3f v;
  for (int c = 0; c < 3; ++c) {
    const float top = (1 - ax) * img.at<cv::Vec3b>(y0, x0)[c] + ax * img.at<cv::Vec3b>(y0, x0 + 1)[c];
    const float bottom = (1 - ax) * img.at<cv::Vec3b>(y0 + 1, x0)[c] + ax * img.at<cv::Vec3b>(y0 + 1, x0 + 1)[c];
    v[c] = (1 - ay) * top + ay * bottom;
  }
  return v;
}

TEST(TextureAtlas, BakeRowKernelMatchesBilinearSampling) {
  // Noise (the worst case for fixed-point weights); sources everywhere,
  // including the last row and column, outside the image and on its border.
  std::mt19937 rng(11);
  for (const cv::Size size : {cv::Size(37, 23), cv::Size(2, 2), cv::Size(640, 480)}) {
    cv::Mat img(size, CV_8UC3);
    cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(256));
    std::uniform_real_distribution<float> ux(-3.0f, size.width + 2.0f), uy(-3.0f, size.height + 2.0f);
    const int n = 500;
    std::vector<float> xs(n), ys(n);
    for (int i = 0; i < n; ++i) {
      xs[i] = ux(rng);
      ys[i] = uy(rng);
    }
    xs[0] = size.width - 1.0f;  // the bottom-right pixel exactly
    ys[0] = size.height - 1.0f;
    xs[1] = size.width - 1.5f;  // inside the last pixel pair of the last row
    ys[1] = size.height - 1.25f;
    xs[2] = std::numeric_limits<float>::quiet_NaN();  // clamped to column 0 (fresh), or outside (blend)
    cv::Mat old(1, n, CV_8UC3);
    cv::randu(old, cv::Scalar::all(0), cv::Scalar::all(256));
    for (const BakeMode mode : {BakeMode::kFresh, BakeMode::kFreshNearest, BakeMode::kBlend}) {
      const bool fresh = mode != BakeMode::kBlend;
      for (const auto& [a, b] : {std::pair{0.0f, 1.0f}, std::pair{0.25f, 0.75f}, std::pair{0.6f, 0.7f}, std::pair{0.0f, 1.3f}}) {
        if (fresh && a != 0.0f) continue;
        cv::Mat fast = old.clone();
        bake_row(img, xs.data(), ys.data(), n, mode, a, b, fast.ptr<cv::Vec3b>(0));
        const float W1 = size.width - 1.0f, H1 = size.height - 1.0f;
        for (int i = 0; i < n; ++i) {
          const bool inside = xs[i] >= 0 && ys[i] >= 0 && xs[i] <= W1 && ys[i] <= H1;
          const cv::Vec3b o = old.at<cv::Vec3b>(0, i), got = fast.at<cv::Vec3b>(0, i);
          if (!fresh && !inside) {
            EXPECT_EQ(got, o) << "a source outside the image leaves the texel";
            continue;
          }
          const float x = std::isnan(xs[i]) ? 0.0f : std::clamp(xs[i], 0.0f, W1), y = std::clamp(ys[i], 0.0f, H1);
          const cv::Vec3f s = mode == BakeMode::kFreshNearest
                                  ? cv::Vec3f(img.at<cv::Vec3b>(static_cast<int>(std::lround(y)), static_cast<int>(std::lround(x))))
                                  : bilinear_reference(img, x, y);
          for (int c = 0; c < 3; ++c) {
            const float want = std::clamp((fresh ? 0.0f : a * o[c]) + b * s[c], 0.0f, 255.0f);
            // Positions to the nearest 1/128 px: on noise (up to 255 grey
            // levels a pixel) a sample moves by up to 1 grey level per axis,
            // and the result is rounded.
            ASSERT_NEAR(got[c], want, 0.51 + 2.0 * b) << size << " texel " << i << " at " << xs[i] << ", " << ys[i];
          }
        }
      }
    }
  }
}

}  // namespace
}  // namespace seamesh
