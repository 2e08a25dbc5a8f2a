#pragma once
// Estimated against true depth maps (`seamesh eval depth`), over any number
// of frames: the share of compared pixels off by more than 1 px of disparity
// and by more than 5 % of the true depth, the median absolute errors, and the
// density (the share of pixels with true depth that have an estimate).
// Medians come from fine histograms (0.1 mm, 0.005 px), so memory does not
// grow with the number of frames.
#include <cstddef>
#include <opencv2/core.hpp>
#include <vector>

namespace seamesh {

struct DepthErrorStats {
  size_t truth_pixels = 0;  // pixels with true depth
  size_t compared = 0;      // of those, with an estimate
  double density = 0;       // compared / truth_pixels
  double bad_1px = 0;       // share of compared with |bf/est - bf/true| > 1 px
  double bad_5pct = 0;      // share of compared with |est - true| > 5 % of true
  double median_abs_m = 0;  // median |est - true|, m
  double median_disp_px = 0;  // median |bf/est - bf/true|, px
};

class DepthErrorAccumulator {
 public:
  // bf: baseline x fx of the pair, px m (for the disparity figures).
  explicit DepthErrorAccumulator(double bf);
  // estimate, truth: CV_32F metres of one size; NaN or <= 0 = none. Throws
  // Error on a size or type mismatch.
  void add(const cv::Mat& estimate_m, const cv::Mat& truth_m);
  DepthErrorStats stats() const;

 private:
  double bf_;
  size_t truth_ = 0, compared_ = 0, bad1_ = 0, bad5_ = 0;
  std::vector<size_t> abs_hist_, disp_hist_;
};

}  // namespace seamesh
