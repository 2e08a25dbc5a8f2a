#pragma once
// The water as the physical enhancer (physical_enhancer.h) estimates it from
// the RGB-D frames themselves.
//
// Valid depth is split into depth_bins bins; in each bin the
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
// measurable (>= 5 DN) count, since extinct bins carry no slope. The direct
// signal's attenuation beta_D is that beta (Enhance.direct_attenuation:
// shared), or the grey-world slope shrunk towards it (greyworld). McGlamery's
// forward scatter raises the direct transmission t = exp(-beta_D z) by a
// factor between 1 and 2 - t. Over the ranges a camera sees it is close to a
// constant factor (an exposure), which neither one view nor the depth-bin
// statistics of a sequence tell from the scene's own brightness
// (docs/water_models.md), so by default (Enhance.forward_scatter_rule:
// bounded) it enters as a fixed share phi (Enhance.forward_scatter_share) of
// the strongest gain in log, T_D(z) = t (2 - t)^phi
// (gain_direct_transmission; phi 1/2 is the geometric mean of the two ends,
// bounded_direct_transmission); the rule "ratio" uses
//     T_D(z) = t (1 + max(0, exp(-G z) - t)),  G = forward_scatter * min_c beta_D,c.
// A grey-world white balance (strength white_balance) and the scene's mean
// colour (the Wiener prior, inversion_at) are computed on the restored
// samples.
//
#include <array>
#include <deque>
#include <limits>
#include <opencv2/core.hpp>
#include <vector>

#include "seamesh/water/enhancer.h"

namespace seamesh {

// The water as the physical enhancer sees it (RGB order, per metre of the
// depth it was given).
struct WaterEstimate {
  std::array<double, 3> beta{0, 0, 0};            // attenuation of the backscatter (beta_B)
  // Attenuation of the direct signal (beta_D; 0 in a channel: the same as
  // beta). Akkaynak and Treibitz (CVPR 2018): it differs from beta_B.
  std::array<double, 3> beta_D{0, 0, 0};
  double fs_G = 0;                                // forward-scatter G of T_D (0: none)
  // The bounded rule instead of fs_G: T_D = t (2 - t)^fs_phi (gain_direct_transmission).
  bool fs_bounded = false;
  double fs_phi = 0.5;
  // The grey-world beta_D of the last estimate (diagnostic; NaN when fewer
  // than 3 bins had a measurable direct signal).
  std::array<double, 3> beta_greyworld{0, 0, 0};
  std::array<double, 3> B_inf{0, 0, 0};
  std::array<double, 3> wb_gain{1, 1, 1};
  // The scene's mean reflectance per channel (RGB, 0..1), the value a nearly
  // extinct channel is restored to by the Wiener inversion: the mean of the
  // restored samples weighted by their reliability.
  std::array<double, 3> prior_mean{0.5, 0.5, 0.5};
  double median_depth_m = 0;
  // How much water the estimate holds: 1 - the mean over channels of the
  // backscatter transmission exp(-beta z) at the median depth (0: none).
  double strength = 0;
  // Per channel (RGB): the rise of the fitted backscatter over the depth
  // span of the pooled bins, in units of the dark samples' scatter below
  // the curve (backscatter_evidence).
  std::array<double, 3> evidence{0, 0, 0};
  // How much of the restoration is applied, 0 (identity: no water found) to
  // 1 (water_weight).
  double water_weight = 1;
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

// Transmission of the direct signal with McGlamery's forward scatter (a
// blurred copy weighted by max(0, exp(-G z) - exp(-beta z))) counted in:
// exp(-beta z) (1 + max(0, exp(-G z) - exp(-beta z))); G = 0: exp(-beta z).
double direct_transmission(double beta, double G, double z);
// McGlamery's forward scatter raises the direct transmission t = exp(-beta z)
// by a factor 1 + exp(-G z) - t, between 1 (G >= beta: none) and 2 - t
// (G = 0), and G cannot be told from the frames. The bounded rule takes the
// geometric mean of the two ends, t sqrt(2 - t): whatever G in [0, beta] the
// water has, the restored brightness is off by at most sqrt(2 - t) either
// way (a factor 1.41 at most), where assuming one end could be off by 2 - t.
double bounded_direct_transmission(double beta, double z);
// t (2 - t)^phi, t = exp(-beta z): the direct transmission with a share phi
// (0..1, in log) of McGlamery's strongest forward-scatter gain 2 - t
// (phi 1/2: bounded_direct_transmission).
double gain_direct_transmission(double beta, double z, double phi);
// The direct transmission of channel c (RGB) at depth z under estimate w.
double direct_transmission(const WaterEstimate& w, int c, double z);

// The inversion of one channel at one range as the affine map
// J = gain I - offset (I, J in 0..1, before white balance), for direct
// transmission t, backscatter B at that range and the scene's mean mu.
// o.inversion "clamp": gain 1 / max(t, t0), offset B gain. "wiener": the
// linear least-squares estimate of J from I = t J + B + n with J of mean mu
// and variance s^2 and noise of variance n^2, t0 = n / s = min_transmission:
// gain k = t / (t^2 + t0^2), J = k (I - B) + (1 - k t) mu. Where t >> t0 it is
// the plain inversion; towards extinction it tends to mu instead of
// amplifying noise, with a gain at most 1 / (2 t0).
struct Inversion {
  double gain = 1, offset = 0;
};
Inversion inversion_at(double t, double backscatter, double mu, const EnhanceOptions& o);

// The significance of the backscatter in one channel: the fitted curve
// B_inf (1 - exp(-beta z)) rises between the nearest and the farthest bin
// by B_inf (exp(-beta z_lo) - exp(-beta z_hi)); the dark samples scatter
// about it, and only their part below the curve is free of object signal
// (the fit's one-sided contamination model), so the rise is divided by the
// rms of the negative residuals (at least 1 DN). Water lifts the floor of
// every pixel smoothly with range: a large ratio. In air the darkest pixel
// of a depth bin is whatever dark object happens to lie there: any trend is
// small against its scatter.
double backscatter_evidence(const std::vector<double>& z, const std::vector<double>& dark, double beta, double B_inf);

// The share of the restoration to apply: 0 below o.water_evidence (the
// largest channel's evidence), rising linearly to 1 at twice it; 1 when
// o.water_evidence is 0 (always restore).
double water_weight(const WaterEstimate& w, const EnhanceOptions& o);

// WaterEstimate::strength of w's beta and median depth.
double water_strength(const WaterEstimate& w);

// One estimate from a frame (pooled with `pool` when given, which is then
// updated), no temporal smoothing. Returns valid=false when
// the frame has too few valid depth samples (< 100 at the stride) or fewer
// than 3 populated bins.
WaterEstimate estimate_water(const cv::Mat& bgr, const cv::Mat& depth_m, const EnhanceOptions& o,
                             WaterPool* pool = nullptr);

// One backscatter fit at a fixed attenuation: y = A + C exp(-beta z), A the
// veiling light B_inf, sse its (weighted or robust) cost.
struct BackscatterFit {
  double beta = 0, A = 0, sse = std::numeric_limits<double>::infinity();
};

// Weighted least squares y = A + C e^{-b z} with 0 <= A <= 1 and
// 0 <= J_dark = A + C <= 1, for a fixed b; e[i] = exp(-b z_i), w[i] >= 0.
// All weights 0: sse stays infinite.
BackscatterFit fit_fixed_beta(const std::vector<double>& e, const std::vector<double>& y, const std::vector<double>& w,
                              double b);

// Robust version: the dark samples of a bin are contaminated upwards only
// (a bin without truly dark objects reads backscatter plus object signal),
// so residuals above the curve get Cauchy weights 1 / (1 + (r / s)^2) in a
// few reweighting rounds while those below keep their weight. Returns the
// fit with sse = the robust cost (Cauchy above, squares below).
BackscatterFit fit_fixed_beta_robust(const std::vector<double>& e, const std::vector<double>& y,
                                     const std::vector<double>& w0, double b, double s);

// The direct-signal attenuation beta_D of one channel from the depth bins
// (depth z, weight w, mean colour 0..1), Sea-thru's grey world per depth bin,
// shrunk in log space towards beta_B; clamped to [o.beta_min, o.beta_max].
// Returns beta_B when fewer than 3 bins carry direct signal.
double direct_attenuation(const std::vector<double>& z, const std::vector<double>& w, const std::vector<double>& mean,
                          double beta_B, double B_inf, const EnhanceOptions& o);

}  // namespace seamesh
