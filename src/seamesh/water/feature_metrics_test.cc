#include "seamesh/water/feature_metrics.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "seamesh/core/testing.h"

namespace seamesh {
namespace {

cv::Mat texture(int w, int h, uint64_t seed) { return testing::random_texture(w, h, seed, 1.2); }

TEST(FeatureMetrics, CountsAndMatches) {
  cv::Mat flat(120, 160, CV_8UC3, cv::Scalar(90, 90, 90));
  EXPECT_EQ(gftt_count(flat), 0);
  EXPECT_EQ(orb_count(flat), 0);
  cv::Mat board(240, 320, CV_8UC1);
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x) board.at<uchar>(y, x) = ((x / 20 + y / 20) % 2) ? 220 : 30;
  EXPECT_GE(gftt_count(board), 100);  // 15 x 11 inner corners
  EXPECT_EQ(gftt_count_absolute(board), gftt_count(board));
  // A faint board: the relative count does not change with contrast, the
  // absolute one drops every corner below gftt_min_contrast_dn.
  cv::Mat faint = board * (5.0 / 190.0) + 100;
  EXPECT_GE(gftt_count(faint), 100);
  EXPECT_EQ(gftt_count_absolute(faint), 0);
  cv::Mat strong = board * (20.0 / 190.0) + 100;
  EXPECT_GE(gftt_count_absolute(strong), 100);
  // Sensor-like noise alone (sd 2.7 DN) is corners to the relative count only.
  cv::Mat noise(240, 320, CV_8UC1);
  cv::randn(noise, 128, 2.7);
  EXPECT_GT(gftt_count(noise), 500);
  EXPECT_LT(gftt_count_absolute(noise), 20);
  EXPECT_NEAR(ideal_corner_response(24.0), 4.0 * ideal_corner_response(12.0), 1e-12);
  cv::Mat tex = texture(320, 240, 4), shifted;
  cv::GaussianBlur(tex, tex, cv::Size(0, 0), 2.0);
  cv::normalize(tex, tex, 0, 255, cv::NORM_MINMAX);
  cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, 4, 0, 1, 3);
  cv::warpAffine(tex, shifted, M, tex.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  int inl = orb_inlier_matches(tex, shifted);
  EXPECT_GT(inl, 50);
  EXPECT_EQ(inl, orb_inlier_matches(tex, shifted));  // deterministic
}

}  // namespace
}  // namespace seamesh
