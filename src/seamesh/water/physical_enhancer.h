#pragma once
// Depth-aware enhancement in the manner of Sea-thru (Akkaynak & Treibitz,
// CVPR 2019), estimated from the RGB-D frames themselves, inverting the
// Jaffe-McGlamery model of water_model.h.
//
// Estimation (every estimate_every frames or on request, on a subsampled
// frame): valid depth is split into depth_bins bins; in each bin the
// dark_quantile of each channel samples the backscatter plus the residual of
// the darkest objects. Per channel the model
//     y(z) = B_inf + (J_dark - B_inf) exp(-beta z)
// is fitted: beta on a log grid, (B_inf, J_dark) by least squares with
// 0 <= B_inf, J_dark <= 1, robustly: a bin without dark objects reads
// backscatter plus object signal, so residuals above the curve get Cauchy
// weights (scale 3 DN) while those below keep theirs. Dark samples alone
// often leave beta undetermined (backscatter saturates within a few
// metres), so the fit is scored with soft priors: B_inf near the colour of
// the farthest 2 % of samples (at range mostly backscatter), and agreement
// of Sea-thru's grey-world attenuation with the hypothesis: after the
// backscatter is removed, the mean of each depth bin falls as T_D(z) when
// reflectance does not depend on range; only bins whose direct signal is
// measurable (>= 5 DN) count, since extinct bins carry no slope. One beta
// per channel serves backscatter and direct signal, as in the model; the
// direct transmission counts McGlamery's forward scatter (a blurred copy of
// the direct signal weighted by exp(-G z) - exp(-beta z)):
//     T_D(z) = exp(-beta z) (1 + max(0, exp(-G z) - exp(-beta z))),
// G = forward_scatter * min_c beta_c. G is not identifiable from one view's
// statistics (at 2-6 m it is a brightness factor of about 1.3 that the
// reflectance absorbs), so it is a prior; without it the restored image is
// too bright and the fit compensates by biasing beta low.
// A grey-world white balance (strength white_balance) is computed on the
// restored samples.
// Estimates are smoothed over time (beta in log space).
//
// Per frame: one pass with a depth-indexed LUT per channel,
//     J = (I - B_inf (1 - exp(-beta z))) / max(T_D(z), min_transmission) * wb,
// applied to the 3x3 local mean, while the detail (I - mean) gets the
// Wiener-shrunk gain g T^2 / (T^2 + denoise): at low transmission the
// inverse gain would amplify sensor noise more than signal.
// Invalid depth takes the valid mean of its 8x8 block, or the push-pull fill
// of the block grid (the rule of depth_fill.h at block resolution).
// Before the first successful estimate (a frame without valid depth) the
// image is returned unchanged.
#include <array>
#include <cstdint>
#include <deque>
#include <vector>

#include "seamesh/water/enhancer.h"

namespace seamesh {

// The water as the physical enhancer sees it (RGB order, per metre of the
// depth it was given).
struct WaterEstimate {
  std::array<double, 3> beta{0, 0, 0};            // attenuation (backscatter and direct signal)
  double fs_G = 0;                                // forward-scatter G of T_D (0: none)
  // The grey-world beta_D of the last estimate (diagnostic; NaN when fewer
  // than 3 bins had a measurable direct signal).
  std::array<double, 3> beta_greyworld{0, 0, 0};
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
// Transmission of the direct signal with McGlamery's forward scatter (a
// blurred copy weighted by max(0, exp(-G z) - exp(-beta z))) counted in:
// exp(-beta z) (1 + max(0, exp(-G z) - exp(-beta z))); G = 0: exp(-beta z).
double direct_transmission(double beta, double G, double z);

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
  // Uses a known water (e.g. measured elsewhere, or the true parameters of a
  // synthetic degradation for diagnostics) and stops estimating. Needs
  // w.valid and w.median_depth_m > 0 (it sizes the depth LUT).
  void set_known_water(const WaterEstimate& w);

 private:
  void rebuild_lut(double zmax_m);
  EnhanceOptions o_;
  WaterEstimate est_;
  WaterPool pool_;
  int frames_since_ = -1;  // -1: estimate on the next frame
  bool known_ = false;
  struct Entry {
    float b[3];   // backscatter times the mean gain, BGR, DN
    float gd[3];  // gain of the pixel (the detail gain), BGR
    float gm[3];  // extra gain of the 3x3 sum ((mean gain - detail gain) / 9), BGR
  };
  std::vector<int> kidx_;          // per-row scratch: LUT index of each pixel
  std::vector<uint16_t> vsum_;     // per-row scratch: 3-row vertical sums, padded
  std::vector<float> coef_;        // per-row scratch: detail gain, sum gain, offset per sample
  std::vector<Entry> lut_;
  float lut_inv_step_ = 0;
};

}  // namespace seamesh
