#include "seamesh/eval/depth_error.h"

#include <gtest/gtest.h>

#include <cmath>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

TEST(DepthError, CountsBadPixelsAgainstTheTruth) {
  // Truth 2 m everywhere except one pixel with none; bf 60 -> disparity 30 px.
  cv::Mat truth(10, 10, CV_32F, cv::Scalar(2.0f));
  truth.at<float>(0, 0) = std::nanf("");
  cv::Mat est = truth.clone();
  // Row 1: 2.02 m (1 %: 0.3 px). Row 2: 2.2 m (10 %: 2.7 px). Row 3: no estimate.
  est.row(1).setTo(2.02f);
  est.row(2).setTo(2.2f);
  est.row(3).setTo(std::nanf(""));
  DepthErrorAccumulator acc(60.0);
  acc.add(est, truth);
  const DepthErrorStats s = acc.stats();
  EXPECT_EQ(s.truth_pixels, 99u);
  EXPECT_EQ(s.compared, 89u);
  EXPECT_NEAR(s.density, 89.0 / 99.0, 1e-12);
  EXPECT_NEAR(s.bad_5pct, 10.0 / 89.0, 1e-12);
  EXPECT_NEAR(s.bad_1px, 10.0 / 89.0, 1e-12);
  EXPECT_NEAR(s.median_abs_m, 0.0, 1e-4);  // most pixels exact
  // A second frame accumulates.
  acc.add(est, truth);
  EXPECT_EQ(acc.stats().compared, 178u);
  EXPECT_THROW(acc.add(est, cv::Mat(5, 5, CV_32F)), Error);
  EXPECT_THROW(DepthErrorAccumulator(0.0), Error);
}

TEST(DepthError, MedianOfTheErrors) {
  cv::Mat truth(1, 5, CV_32F, cv::Scalar(1.0f));
  cv::Mat est = (cv::Mat_<float>(1, 5) << 1.01f, 1.02f, 1.03f, 1.04f, 1.05f);
  DepthErrorAccumulator acc(50.0);
  acc.add(est, truth);
  EXPECT_NEAR(acc.stats().median_abs_m, 0.03, 2e-4);
  EXPECT_NEAR(acc.stats().median_disp_px, 50.0 - 50.0 / 1.03, 0.01);
}

}  // namespace
}  // namespace seamesh
