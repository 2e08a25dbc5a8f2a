#include "seamesh/mapping/view_diagnostics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

PinholeCamera small_camera() { return PinholeCamera(80, 60, 50, 50, 40, 30); }

size_t kind(const UncoveredBreakdown& b, UncoveredKind k) { return b.by_kind[static_cast<size_t>(k)]; }

// A frontal plane at 1 m, fully covered but for one square hole in the middle.
TEST(ClassifyUncovered, AHoleInAFrontalPlaneIsOther) {
  const PinholeCamera cam = small_camera();
  const cv::Mat depth(60, 80, CV_32F, cv::Scalar(1.0f));
  cv::Mat covered(60, 80, CV_8U, cv::Scalar(255));
  covered(cv::Rect(35, 25, 6, 5)).setTo(0);
  cv::Mat kinds;
  const UncoveredBreakdown b = classify_uncovered(depth, covered, cv::Mat(), cam, UncoveredOptions{}, &kinds);
  EXPECT_EQ(b.valid, 80u * 60u);
  EXPECT_EQ(b.uncovered, 30u);
  EXPECT_EQ(kind(b, UncoveredKind::kOther), 30u);
  EXPECT_EQ(b.in_small_regions, 30u);
  EXPECT_EQ(kinds.at<uchar>(27, 37), static_cast<uchar>(UncoveredKind::kOther));
  EXPECT_EQ(kinds.at<uchar>(10, 10), 255);
}

TEST(ClassifyUncovered, BorderHoleEdgeObliqueAndFarAreTold) {
  const PinholeCamera cam = small_camera();
  cv::Mat depth(60, 80, CV_32F, cv::Scalar(1.0f));
  depth(cv::Rect(40, 0, 40, 60)).setTo(2.0f);                 // a step: a depth edge at x = 40
  depth.at<float>(30, 20) = std::nan("");                      // a pixel without depth
  depth(cv::Rect(45, 20, 25, 25)).setTo(4.0f);                 // far (and an edge around it)
  const cv::Mat covered(60, 80, CV_8U, cv::Scalar(0));         // nothing covered
  const UncoveredOptions o;
  const UncoveredBreakdown b = classify_uncovered(depth, covered, cv::Mat(), cam, o, nullptr);
  EXPECT_EQ(b.uncovered, b.valid);
  EXPECT_EQ(b.in_small_regions, 0u);  // one region
  EXPECT_GT(kind(b, UncoveredKind::kBorder), 0u);
  EXPECT_EQ(kind(b, UncoveredKind::kDepthHole), 9u * 9u - 1u);  // the 9x9 around the pixel, less itself
  EXPECT_GT(kind(b, UncoveredKind::kDepthEdge), 0u);
  EXPECT_GT(kind(b, UncoveredKind::kFar), 0u);
  EXPECT_EQ(kind(b, UncoveredKind::kOblique), 0u);
  size_t sum = 0;
  for (size_t n : b.by_kind) sum += n;
  EXPECT_EQ(sum, b.uncovered);

  // A plane whose normal is 70 degrees off the optical axis (about the y
  // axis), through (0, 0, 1): z = c / (n . (u, v, 1)); no depth where it
  // turns away. With a loose edge test (its depth changes fast) and a
  // cosine threshold of 0.6, the part seen at more than 53 degrees is oblique.
  cv::Mat slanted(60, 80, CV_32F, cv::Scalar(std::nan("")));
  const double sn = std::sin(70 * M_PI / 180), cs = std::cos(70 * M_PI / 180);
  for (int y = 0; y < 60; ++y)
    for (int x = 30; x < 80; ++x) slanted.at<float>(y, x) = static_cast<float>(cs / (cs + sn * (x - 40) / 50.0));
  UncoveredOptions lo = o;
  lo.edge_abs_m = 10;
  lo.oblique_cos = 0.6;
  const UncoveredBreakdown s = classify_uncovered(slanted, covered, cv::Mat(), cam, lo, nullptr);
  EXPECT_GT(kind(s, UncoveredKind::kOblique), s.uncovered / 4);
  EXPECT_EQ(kind(s, UncoveredKind::kDepthEdge), 0u);
  lo.oblique_cos = 0.1;
  EXPECT_EQ(kind(classify_uncovered(slanted, covered, cv::Mat(), cam, lo, nullptr), UncoveredKind::kOblique), 0u);
}

TEST(ClassifyUncovered, WrongSizesAreRefused) {
  const PinholeCamera cam = small_camera();
  const cv::Mat depth(60, 80, CV_32F, cv::Scalar(1.0f));
  EXPECT_THROW(classify_uncovered(depth, cv::Mat(50, 80, CV_8U), cv::Mat(), cam, {}, nullptr), Error);
  EXPECT_THROW(classify_uncovered(depth, cv::Mat(60, 80, CV_32F), cv::Mat(), cam, {}, nullptr), Error);
}

TEST(SplitColourError, ErrorOnAFaceBoundaryGoesToTheSeamZone) {
  const cv::Mat depth(40, 40, CV_32F, cv::Scalar(1.0f));
  const cv::Mat covered(40, 40, CV_8U, cv::Scalar(255));
  cv::Mat face(40, 40, CV_32S, cv::Scalar(0));
  face(cv::Rect(20, 0, 20, 40)).setTo(1);
  const cv::Mat real(40, 40, CV_8UC3, cv::Scalar(100, 100, 100));
  cv::Mat render = real.clone();
  render(cv::Rect(19, 0, 2, 40)).setTo(cv::Scalar(110, 110, 110));  // a seam 10 grey levels off
  const ErrorSplit s = split_colour_error(render, real, covered, covered, face, depth, UncoveredOptions{});
  EXPECT_EQ(s.pixels[static_cast<size_t>(ErrorZone::kOutline)], 0u);
  EXPECT_EQ(s.pixels[static_cast<size_t>(ErrorZone::kFaceEdge)], 2u * 40u);
  EXPECT_DOUBLE_EQ(s.error_share(ErrorZone::kFaceEdge), 1.0);
  EXPECT_NEAR(s.psnr_db(ErrorZone::kFaceEdge), 20 * std::log10(255.0 / 10.0), 1e-9);
  EXPECT_TRUE(std::isinf(s.psnr_db(ErrorZone::kInterior)));
}

}  // namespace
}  // namespace seamesh
