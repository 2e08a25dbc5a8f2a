#include "seamesh/water/feature_metrics.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {
cv::Mat to_gray(const cv::Mat& img) {
  if (img.empty() || img.depth() != CV_8U) throw Error("feature metrics: image must be non-empty 8-bit");
  if (img.channels() == 1) return img;
  cv::Mat g;
  cv::cvtColor(img, g, cv::COLOR_BGR2GRAY);
  return g;
}
}  // namespace

int gftt_count(const cv::Mat& img, const FeatureMetricOptions& o) {
  std::vector<cv::Point2f> pts;
  cv::goodFeaturesToTrack(to_gray(img), pts, o.gftt_max_corners, o.gftt_quality, o.gftt_min_distance_px);
  return static_cast<int>(pts.size());
}

double ideal_corner_response(double contrast_dn) {
  // Responses scale with the square of contrast; measure a 100 DN corner.
  cv::Mat img(32, 32, CV_8UC1, cv::Scalar(50));
  img(cv::Rect(16, 16, 16, 16)).setTo(150);
  cv::Mat eig;
  cv::cornerMinEigenVal(img, eig, 3, 3);
  double mx = 0;
  cv::minMaxLoc(eig, nullptr, &mx);
  return mx * (contrast_dn / 100.0) * (contrast_dn / 100.0);
}

int gftt_count_absolute(const cv::Mat& img, const FeatureMetricOptions& o) {
  cv::Mat g = to_gray(img), eig;
  cv::cornerMinEigenVal(g, eig, 3, 3);
  double mx = 0;
  cv::minMaxLoc(eig, nullptr, &mx);
  const double thr = ideal_corner_response(o.gftt_min_contrast_dn);
  if (mx < thr) return 0;
  std::vector<cv::Point2f> pts;
  // goodFeaturesToTrack thresholds at quality * max: quality = thr / max.
  cv::goodFeaturesToTrack(g, pts, o.gftt_max_corners, thr / mx, o.gftt_min_distance_px);
  return static_cast<int>(pts.size());
}

int orb_count(const cv::Mat& img, const FeatureMetricOptions& o) {
  std::vector<cv::KeyPoint> kp;
  cv::ORB::create(o.orb_features)->detect(to_gray(img), kp);
  return static_cast<int>(kp.size());
}

int orb_inlier_matches(const cv::Mat& img1, const cv::Mat& img2, const FeatureMetricOptions& o) {
  auto orb = cv::ORB::create(o.orb_features);
  std::vector<cv::KeyPoint> k1, k2;
  cv::Mat d1, d2;
  orb->detectAndCompute(to_gray(img1), cv::noArray(), k1, d1);
  orb->detectAndCompute(to_gray(img2), cv::noArray(), k2, d2);
  if (k1.size() < 8 || k2.size() < 8) return 0;
  cv::BFMatcher m(cv::NORM_HAMMING);
  std::vector<std::vector<cv::DMatch>> knn;
  m.knnMatch(d1, d2, knn, 2);
  std::vector<cv::Point2f> p1, p2;
  for (const auto& v : knn)
    if (v.size() == 2 && v[0].distance < o.ratio * v[1].distance) {
      p1.push_back(k1[v[0].queryIdx].pt);
      p2.push_back(k2[v[0].trainIdx].pt);
    }
  if (p1.size() < 8) return 0;
  // OpenCV's RANSAC seeds its own RNG, so the count is deterministic.
  std::vector<uchar> inl;
  cv::Mat F = cv::findFundamentalMat(p1, p2, cv::FM_RANSAC, o.ransac_px, 0.999, inl);
  if (F.empty()) return 0;
  return cv::countNonZero(inl);
}

}  // namespace seamesh
