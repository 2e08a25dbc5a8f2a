#include "seamesh/tracking/orb_extractor.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "seamesh/core/error.h"
#include "seamesh/tracking/place_recognition.h"

namespace seamesh::tracking {
namespace {

cv::Mat textured(int w, int h, unsigned seed) {
  cv::Mat img(h, w, CV_8U);
  cv::RNG rng(seed);
  rng.fill(img, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.5);
  return img;
}

TEST(OrbExtractor, GivesRequestedCountSpreadOverLevelsAndImage) {
  OrbOptions o;
  OrbExtractor orb(o);
  const cv::Mat img = textured(640, 480, 1);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  orb.extract(img, kps, desc);
  EXPECT_GE(kps.size(), 950u);
  EXPECT_LE(kps.size(), 1000u);
  EXPECT_EQ(desc.rows, static_cast<int>(kps.size()));
  EXPECT_EQ(desc.cols, 32);
  std::vector<int> per_level(o.n_levels, 0);
  for (const auto& k : kps) {
    ASSERT_GE(k.octave, 0);
    ASSERT_LT(k.octave, o.n_levels);
    ++per_level[k.octave];
    EXPECT_GE(k.angle, 0.f);
    EXPECT_LT(k.angle, 360.f);
    EXPECT_GE(k.pt.x, 0.f);
    EXPECT_LT(k.pt.x, 640.f);
  }
  for (int l = 0; l < o.n_levels; ++l) EXPECT_GT(per_level[l], 0) << "level " << l;
  EXPECT_GT(per_level[0], per_level[o.n_levels - 1]);
  EXPECT_GT(grid_coverage(kps, img.size(), 16, 12), 0.9);
}

TEST(OrbExtractor, LowContrastCellsFallBackToMinThreshold) {
  // Left half: strong texture; right half: faint texture that only the low threshold sees.
  cv::Mat img = textured(640, 480, 2);
  cv::Mat right = img(cv::Rect(320, 0, 320, 480));
  right.convertTo(right, CV_8U, 0.35, 100);
  OrbOptions o;
  OrbExtractor orb(o);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  orb.extract(img, kps, desc);
  int right_count = 0;
  for (const auto& k : kps) right_count += k.pt.x > 340;
  EXPECT_GT(right_count, 150) << "faint half got too few corners";
}

TEST(OrbExtractor, DescriptorsAreRotationInvariant) {
  const cv::Mat img = textured(640, 480, 3);
  cv::Mat rot;
  const cv::Mat R = cv::getRotationMatrix2D(cv::Point2f(320, 240), 30, 1.0);
  cv::warpAffine(img, rot, R, img.size());
  OrbExtractor orb(OrbOptions{});
  std::vector<cv::KeyPoint> k1, k2;
  cv::Mat d1, d2;
  orb.extract(img, k1, d1);
  orb.extract(rot, k2, d2);
  // Count keypoints whose rotated position has a keypoint with a close descriptor.
  int good = 0, tested = 0;
  for (size_t i = 0; i < k1.size(); ++i) {
    if (k1[i].octave != 0) continue;
    const cv::Point2f p(R.at<double>(0, 0) * k1[i].pt.x + R.at<double>(0, 1) * k1[i].pt.y + R.at<double>(0, 2),
                        R.at<double>(1, 0) * k1[i].pt.x + R.at<double>(1, 1) * k1[i].pt.y + R.at<double>(1, 2));
    if (p.x < 60 || p.y < 60 || p.x > 580 || p.y > 420) continue;
    ++tested;
    for (size_t j = 0; j < k2.size(); ++j)
      if (k2[j].octave == 0 && cv::norm(k2[j].pt - p) < 2.0 && cv::norm(d1.row(i), d2.row(j), cv::NORM_HAMMING) < 64) {
        ++good;
        break;
      }
  }
  ASSERT_GT(tested, 50);
  EXPECT_GT(good, tested / 3);
}

TEST(OrbOptions, BadValuesAreRejected) {
  OrbOptions o;
  o.min_th_fast = 30;
  EXPECT_THROW(o.check(), SettingsError);
  o = OrbOptions{};
  o.scale_factor = 1.0;
  EXPECT_THROW(OrbExtractor{o}, SettingsError);
}

TEST(PlaceRecognition, FindsTheMatchingThumbnail) {
  std::vector<cv::Mat> db;
  for (unsigned s = 10; s < 20; ++s) db.push_back(tiny_image(textured(640, 480, s)));
  // A slightly shifted, darker view of image 4.
  cv::Mat q = textured(640, 480, 14);
  cv::Mat shifted;
  const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, 12, 0, 1, -8);
  cv::warpAffine(q, shifted, M, q.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  shifted.convertTo(shifted, CV_8U, 0.7, 10);
  const auto ranked = rank_places(tiny_image(shifted), db, 3);
  ASSERT_EQ(ranked.size(), 3u);
  EXPECT_EQ(ranked[0].first, 4);
}

}  // namespace
}  // namespace seamesh::tracking
