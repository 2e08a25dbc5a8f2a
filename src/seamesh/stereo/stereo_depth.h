#pragma once
// Depth from a stereo pair, per frame: rectification (maps cached), grey
// conversion and contrast equalisation, OpenCV semi-global matching with a
// left-right check and its parabola fit (1/16 px), a speckle filter,
// confidence invalidation (uniqueness, texture, range), optionally matching
// at half resolution with upsampling guided by the left image, and
// optionally a full-resolution subpixel fit (block_subpixel.h).
// Invalid depth is NaN, so the tracker, the mesher and the physical
// enhancement never see a low-confidence value.
#include <memory>
#include <opencv2/core.hpp>
#include <optional>

#include "seamesh/stereo/rectification.h"
#include "seamesh/stereo/stereo_options.h"

namespace seamesh {

struct StereoDepthResult {
  cv::Mat left_rect;     // BGR8: the rectified left image (the input when there is no calibration)
  cv::Mat disparity_px;  // CV_32F, full-resolution px, NaN = none
  cv::Mat depth_m;       // CV_32F, metres along the optical axis, NaN = none; registered to left_rect
};

class StereoDepth {
 public:
  // bf: baseline x fx of the rectified pair (Camera.bf), px m. calibration:
  // the raw pair's, or nullopt for a pair already rectified. Throws
  // SettingsError for bad options or bf <= 0.
  StereoDepth(const StereoOptions& o, double bf, std::optional<StereoCalibration> calibration = std::nullopt);
  ~StereoDepth();
  // left, right: CV_8UC3 (BGR) or CV_8UC1 of one size. Not thread-safe.
  // Throws Error on a type or size mismatch.
  StereoDepthResult compute(const cv::Mat& left, const cv::Mat& right);
  const StereoOptions& options() const { return o_; }
  double bf() const { return bf_; }

 private:
  struct Impl;
  StereoOptions o_;
  double bf_;
  std::unique_ptr<Impl> impl_;
};

// depth = bf / disparity; NaN where the disparity is NaN or <= 0 or the
// depth exceeds max_depth_m. CV_32F in and out.
cv::Mat disparity_to_depth(const cv::Mat& disparity_px, double bf, double max_depth_m);

// 255 where the mean |horizontal Sobel| / 8 over a block x block window of
// `grey` (CV_8UC1) is at least min_texture grey levels per px, 0 elsewhere.
cv::Mat texture_mask(const cv::Mat& grey, int block, double min_texture);

}  // namespace seamesh
