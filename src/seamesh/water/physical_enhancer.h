#pragma once
// Depth-aware enhancement in the manner of Sea-thru (Akkaynak & Treibitz,
// CVPR 2019), estimated from the RGB-D frames themselves, inverting the
// Jaffe-McGlamery model of water_model.h without assuming its forward scatter.
//
// Estimation (water_estimation.h): every estimate_every frames or on
// request, on a subsampled frame; estimates are smoothed over time (beta in
// log space).
//
// Per frame: one pass with a depth-indexed LUT per channel, the inversion
//     J = wb (g(z) I - o(z)),  g, o from inversion_at (water_estimation.h): by
// default the Wiener estimate k (I - B_inf (1 - exp(-beta z))) + (1 - k T_D) mu,
// k = T_D / (T_D^2 + min_transmission^2), mu the scene's mean colour
// with a gain-aware spatial denoise (EnhanceOptions::denoise): the gain g
// multiplies the sensor noise too, so the image is split into the 5x5 mean
// m5 and two detail bands, d2 = m3 - m5 and d1 = I - m3 (m3: 3x3 mean), and
//     J = g (m5 + w2 d2 + w1 d1) - o.
// The weights come from 7x7 local luma statistics against the sensor noise
// variance N of the luma (NoiseModel, estimated from the frames' luma on
// estimation frames, smoothed like the water), with G^2 the luma noise gain
// of the pixel's depth (sum k_c^2 g_c^2 / sum k_c^2, k: luma weights) and
// the margin rule r_b = 1 + (margin_b - 1)(1 - 1/G^2). The fine band reads
// the local variance V (texture at any scale in the window, what ORB
// matches): S_1 = max(0, V - r_1 N). The coarse band reads its own energy,
// E_2 the 7x7 mean of the squared coarse luma band (m3 - m5)^2, against its
// own noise power n_2 N: S_2 = max(0, E_2 - r_2 n_2 N). A smooth ramp or
// shading has a large V but no coarse-band energy, so its amplified noise
// goes there (the weak corners it formed were what GFTT, with a threshold
// relative to the strongest corner, counted above the clean image). Per band
// with noise fraction n_b (8/9, 16/225),
//     w_b = min(1, sqrt((S_b + n_b N (1 - denoise) / G^2) / (S_b + n_b N))),
// the amplitude gain of a power subtraction that keeps the structure found
// and, without structure, (1 - denoise) of the sensor's own noise (the
// restored noise power g^2 N scaled back to N). At unit gain the margin is 1
// (a plain local Wiener-type rule); at high gain only clear structure keeps
// its detail. The weights are computed on every second row and column (the
// 7x7 statistics vary slowly), so the per-sample work stays a few
// operations. denoise = 0: the plain per-pixel inversion.
// Invalid depth takes a smooth fill: the 8x8 block means of valid depth,
// holes filled by push-pull (depth_fill.h) and relaxed towards the harmonic
// interpolation of the blocks around them, read bilinearly per pixel.
// Negligible water: the LUT is blended towards the identity by the
// estimate's water_weight (water_estimation.h: the backscatter's
// significance against the darkest samples' scatter), so frames taken in air
// come back unchanged. Before the first successful estimate (a frame without
// valid depth) the image is returned unchanged.
#include <cstdint>
#include <vector>

#include "seamesh/water/enhancer.h"
#include "seamesh/water/water_estimation.h"
#include "seamesh/water/noise_estimate.h"
#include "seamesh/water/track_snr.h"

namespace seamesh {

class PhysicalEnhancer final : public Enhancer {
 public:
  explicit PhysicalEnhancer(const EnhanceOptions& o);
  std::string name() const override { return "physical"; }
  bool needs_depth() const override { return true; }
  cv::Mat enhance(const cv::Mat& bgr, const cv::Mat& depth_m) override;
  void request_estimate() override { frames_since_ = -1; }
  // With track_noise_gain > 0 and water found: sum_c k_c s_c(z) J_c (k: luma
  // weights, J the restored channel, s_c = min(1, track_noise_gain / g_c)
  // for the channel's gain g_c at the pixel's depth), so no channel lifts
  // the sensor noise more than track_noise_gain times. With track_snr > 0,
  // water found and a noise estimate: the blend of track_snr.h. Otherwise
  // empty.
  cv::Mat track_gray() const override { return track_gray_; }
  // The smoothed estimate in use.
  const WaterEstimate& estimate() const { return est_; }
  // The smoothed sensor-noise estimate in use (valid=false: none yet, or
  // denoise = 0).
  const NoiseModel& noise() const { return noise_; }
  // Uses a known water (e.g. measured elsewhere, or the true parameters of a
  // synthetic degradation for diagnostics) and stops estimating. Needs
  // w.valid and w.median_depth_m > 0 (it sizes the depth LUT).
  void set_known_water(const WaterEstimate& w);

 private:
  void rebuild_lut(double zmax_m);
  // The luma noise gain per track_snr.h cell (CV_32F) from the filled 8x8
  // block depths (block_px = 8) and the LUT.
  cv::Mat cell_gains(const cv::Mat& block_depth, int block_px) const;
  EnhanceOptions o_;
  WaterEstimate est_;
  WaterPool pool_;
  NoiseModel noise_;
  TrackSnrBlender snr_blend_;
  int frames_since_ = -1;  // -1: estimate on the next frame
  bool known_ = false;
  struct Entry {
    // Gain per BGR plane, then 1 / luma noise gain^2 (<= 1); backscatter
    // times the gain per BGR plane, minus 0.5 (rounding on truncation), then
    // 0. Four floats each: one 16-byte copy per pixel into the interleaved
    // rows.
    float g[4];
    float b[4];
    // The tracker's weight k_c s_c per BGR plane, then 0.5 (rounding; track_gray()).
    float t[4];
  };
  std::vector<int> fill_x0_;     // per column: block column left of the pixel centre (hole fill)
  std::vector<float> fill_ax_;   // per column: bilinear weight of the block column right of it
  std::vector<int> kidx_;       // per-row scratch: LUT index of each pixel, then the fill's LUT index of each pixel
  std::vector<uint16_t> v3_, v5_;  // per-row scratch: 3- and 5-row vertical sums, padded
  std::vector<float> coef_;     // per-row scratch: gain, offset and band weights per sample
  cv::Mat luma_;                 // luma of the frame (local variance)
  cv::Mat track_gray_;           // the tracker's image of the last frame (empty: none)
  std::vector<int32_t> hsum_;      // per-row scratch: window sums of luma and luma^2
  std::vector<int32_t> sy_, syy_;  // running 7-row sums of luma and luma^2, padded
  std::vector<float> band_;        // squared coarse luma band: 7-row ring, vertical sum, window means
  std::vector<uint16_t> bsum_;     // per-row scratch: 3- and 5-row luma sums of the coarse band
  std::vector<Entry> lut_;
  float lut_inv_step_ = 0;
};

}  // namespace seamesh
