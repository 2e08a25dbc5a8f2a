#pragma once
// Depth-aware enhancement in the manner of Sea-thru (Akkaynak & Treibitz,
// CVPR 2019), estimated from the RGB-D frames themselves.
//
// Estimation (every estimate_every frames or on request, on a subsampled
// frame): valid depth is split into depth_bins bins; in each bin the
// dark_quantile of each channel samples the backscatter plus the residual of
// the darkest objects. Per channel the model
//     y(z) = B_inf + (J_dark - B_inf) exp(-beta z)
// is fitted: beta on a log grid, (B_inf, J_dark) by linear least squares
// with 0 <= B_inf, J_dark <= 1. Dark samples alone often leave beta
// undetermined (backscatter saturates within a few metres), so the fit is
// scored with soft priors: B_inf near the colour of the farthest 2 % of
// samples (at range mostly backscatter), and agreement with Sea-thru's separate
// attenuation beta_D: after the backscatter is removed, the mean of each
// depth bin falls as exp(-beta_D z) when reflectance does not depend on
// range (grey world per depth bin). One beta per channel then serves both
// backscatter and attenuation, as in the image formation model: on real
// scenes beta_D alone is biased because reflectance does depend on range.
// A grey-world white balance (strength white_balance) is computed on the
// restored samples.
// Estimates are smoothed over time (beta in log space).
//
// Per frame: one pass with a depth-indexed LUT per channel,
//     J = (I - B_inf (1 - exp(-beta z))) / max(exp(-beta z), min_transmission) * wb,
// applied to the 3x3 local mean, while the detail (I - mean) gets the
// Wiener-shrunk gain g t^2 / (t^2 + denoise): at low transmission the
// inverse gain would amplify sensor noise more than signal.
// Invalid depth takes the valid mean of its 8x8 block, or the push-pull fill
// of the block grid (the rule of depth_fill.h at block resolution).
// Before the first successful estimate (a frame without valid depth) the
// image is returned unchanged.
#include <array>
#include <deque>
#include <vector>

#include "seamesh/water/enhancer.h"

namespace seamesh {

// The water as the physical enhancer sees it (RGB order, per metre of the
// depth it was given).
struct WaterEstimate {
  std::array<double, 3> beta{0, 0, 0};            // attenuation (direct and backscatter)
  std::array<double, 3> beta_greyworld{0, 0, 0};  // the grey-world beta_D of the last frame (diagnostic)
  std::array<double, 3> B_inf{0, 0, 0};
  std::array<double, 3> wb_gain{1, 1, 1};
  double median_depth_m = 0;
  bool valid = false;
};

// The per-depth-bin statistics of one estimation frame, pooled over the last
// EnhanceOptions::pool_frames estimates: the water changes slowly while the
// depth content of the view changes, so pooling constrains the fit better
// than any single frame.
struct WaterPool {
  struct Bin {
    double z = 0, count = 0;
    std::array<double, 3> dark{0, 0, 0}, mean{0, 0, 0};  // RGB, 0..1
  };
  std::deque<std::vector<Bin>> frames;
  std::deque<std::array<double, 3>> far_colour;  // RGB, 0..1
};

// One estimate from a frame (pooled with `pool` when given, which is then
// updated), no temporal smoothing. Returns valid=false when
// the frame has too few valid depth samples (< 100 at the stride) or fewer
// than 3 populated bins.
WaterEstimate estimate_water(const cv::Mat& bgr, const cv::Mat& depth_m, const EnhanceOptions& o,
                             WaterPool* pool = nullptr);

class PhysicalEnhancer final : public Enhancer {
 public:
  explicit PhysicalEnhancer(const EnhanceOptions& o);
  std::string name() const override { return "physical"; }
  bool needs_depth() const override { return true; }
  cv::Mat enhance(const cv::Mat& bgr, const cv::Mat& depth_m) override;
  void request_estimate() override { frames_since_ = -1; }
  // The smoothed estimate in use.
  const WaterEstimate& estimate() const { return est_; }

 private:
  void rebuild_lut(double zmax_m);
  EnhanceOptions o_;
  WaterEstimate est_;
  WaterPool pool_;
  int frames_since_ = -1;  // -1: estimate on the next frame
  struct Entry {
    float b[3];   // backscatter times the mean gain, BGR, DN
    float gd[3];  // gain of the pixel (the detail gain), BGR
    float gm[3];  // extra gain of the 3x3 mean (mean gain - detail gain), BGR
  };
  std::vector<Entry> lut_;
  float lut_inv_step_ = 0;
};

}  // namespace seamesh
