#pragma once
// Enhancement without depth: robust per-channel white balance (a stretch
// between the stretch_quantile and 1-stretch_quantile of each channel, gain
// capped at max_gain), then CLAHE on luminance applied as a per-pixel gain
// Y'/Y to all three channels (so it raises local contrast without shifting
// hue). The stretch is estimated every estimate_every frames on a
// subsampled frame and smoothed over time; per frame the cost is one LUT
// pass, one grey conversion, CLAHE and one gain pass.
#include <opencv2/imgproc.hpp>

#include "seamesh/water/enhancer.h"

namespace seamesh {

class ClassicEnhancer final : public Enhancer {
 public:
  explicit ClassicEnhancer(const EnhanceOptions& o);
  std::string name() const override { return "classic"; }
  bool needs_depth() const override { return false; }
  cv::Mat enhance(const cv::Mat& bgr, const cv::Mat& depth_m) override;
  void request_estimate() override { frames_since_ = -1; }

 private:
  void estimate(const cv::Mat& bgr);
  EnhanceOptions o_;
  int frames_since_ = -1;
  bool have_ = false;
  double lo_[3] = {0, 0, 0}, gain_[3] = {1, 1, 1};
  cv::Mat lut_;  // 1x256 CV_8UC3
  cv::Ptr<cv::CLAHE> clahe_;
};

}  // namespace seamesh
