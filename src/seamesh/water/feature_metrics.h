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
  // gftt_count_absolute: a corner counts when its Shi-Tomasi response
  // (cornerMinEigenVal, block 3, Sobel 3) is at least that of an ideal
  // corner (one bright quadrant) of this contrast in 8-bit DN. 12 DN is
  // about 5 sigma of the sensor noise of water_model.h at mid grey
  // (sqrt(0.05 * 128 + 0.8^2) = 2.7 DN), so noise alone rarely passes.
  double gftt_min_contrast_dn = 12.0;
  // ORB: at most orb_features keypoints (ORB-SLAM2 uses 1000 per VGA frame;
  // 2000 leaves head-room so the count still tells images apart).
  int orb_features = 2000;
  // Matching: Lowe ratio, then a fundamental matrix by RANSAC with this
  // threshold in pixels.
  double ratio = 0.8;
  double ransac_px = 2.0;
};

// GFTT corners with quality relative to the image's strongest corner
// (cv::goodFeaturesToTrack, as the mesher samples them). On low-contrast
// images the relative threshold falls with the strongest corner, so noise
// and haze can raise the count above that of the clean image.
int gftt_count(const cv::Mat& img, const FeatureMetricOptions& o = {});
// GFTT corners above an absolute response (gftt_min_contrast_dn), same
// spacing and cap: comparable across images of different contrast.
int gftt_count_absolute(const cv::Mat& img, const FeatureMetricOptions& o = {});
// The Shi-Tomasi response of an ideal corner of `contrast_dn` (the
// threshold of gftt_count_absolute).
double ideal_corner_response(double contrast_dn);
int orb_count(const cv::Mat& img, const FeatureMetricOptions& o = {});
// RANSAC-inlier ORB matches between two images (e.g. consecutive frames);
// 0 when fewer than 8 matches survive the ratio test. Deterministic.
int orb_inlier_matches(const cv::Mat& img1, const cv::Mat& img2, const FeatureMetricOptions& o = {});

}  // namespace seamesh
