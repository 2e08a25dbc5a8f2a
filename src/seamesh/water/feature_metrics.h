#pragma once
// Feature metrics that predict how well tracking and meshing will do on an
// image (BGR8 or grey 8-bit).
#include <opencv2/core.hpp>

namespace seamesh {

struct FeatureMetricOptions {
  // GFTT (Shi-Tomasi): at most max_corners, quality relative to the best
  // corner, minimum spacing in pixels (the mesher's GFTT settings).
  int gftt_max_corners = 3000;
  double gftt_quality = 0.01;
  double gftt_min_distance_px = 5.0;
  // ORB: at most orb_features keypoints (ORB-SLAM2 uses 1000 per VGA frame;
  // 2000 leaves head-room so the count still tells images apart).
  int orb_features = 2000;
  // Matching: Lowe ratio, then a fundamental matrix by RANSAC with this
  // threshold in pixels.
  double ratio = 0.8;
  double ransac_px = 2.0;
};

int gftt_count(const cv::Mat& img, const FeatureMetricOptions& o = {});
int orb_count(const cv::Mat& img, const FeatureMetricOptions& o = {});
// RANSAC-inlier ORB matches between two images (e.g. consecutive frames);
// 0 when fewer than 8 matches survive the ratio test. Deterministic.
int orb_inlier_matches(const cv::Mat& img1, const cv::Mat& img2, const FeatureMetricOptions& o = {});

}  // namespace seamesh
