#pragma once
// The tracker's grey image chosen per region by the measured signal-to-noise
// of the fine detail (Enhance.track_snr; docs/water_models.md "The tracker's
// image chosen by the detail's signal-to-noise").
//
// A restoration that is a per-pixel affine map with a slowly varying gain G
// multiplies detail and sensor noise alike, so the restored detail's SNR is
// the raw frame's. Where it is low (far, attenuated or blurred detail) the
// restored luminance holds mostly G-times noise, which forms corners that are
// not there; the raw luminance holds the same detail with its noise at a
// lower gain c. So the tracker gets, per pixel,
//     T = w Y_restored + (1 - w) (c Y_raw + level),   w = s / (s + k),
// s the fine band's signal power over its noise power in a cell of
// kSnrCellPx x kSnrCellPx pixels (fine band: pixel - 3x3 mean of the raw luma;
// noise power 8/9 of the sensor's variance at the cell's mean level, from a
// NoiseModel estimated on the frames), k = track_snr (a Wiener-type weight:
// k = 1 weighs both images equally where the signal equals the noise). The
// cell weights are smoothed over the neighbouring cells (3x3 Gaussian) and
// over frames (running mean), then read bilinearly per pixel, so no cell
// edge reaches the detector. c = min(G, gain) is the fallback's contrast
// gain (G the restoration's luma gain in the cell, so the fallback never
// lifts the noise more than the restoration) and `level` moves it to the
// restored luminance's cell mean; c and level are read bilinearly too.
#include <opencv2/core.hpp>

#include "seamesh/water/noise_estimate.h"

namespace seamesh {

// Side of a cell of the signal-to-noise measure, in pixels.
constexpr int kSnrCellPx = 16;

// Per cell of kSnrCellPx pixels (the last row / column of cells may be
// partial): the fine band's signal power over its noise power,
// max(0, E / (8/9 N(m)) - 1), E the cell's mean squared fine band of the
// 8-bit luma on every second row, m their mean level, N = noise.var(0, m)
// (floored at 0.25 DN^2).
// Returns CV_32F of ceil(rows / cell) x ceil(cols / cell). Throws Error on an
// empty or non-CV_8UC1 luma, or an invalid noise model.
cv::Mat detail_snr_cells(const cv::Mat& luma, const NoiseModel& noise);

// Filled from EnhanceOptions (enhancer.h), which holds the defaults.
struct TrackSnrOptions {
  double k = 0;          // Enhance.track_snr: SNR of equal weight (> 0)
  double smoothing = 1;  // Enhance.track_snr_smoothing: weight of a new frame's cell weights
  double gain = 1;       // Enhance.track_snr_gain: the fallback's largest contrast gain
};

class TrackSnrBlender {
 public:
  explicit TrackSnrBlender(const TrackSnrOptions& o) : o_(o) {}
  // raw_luma: CV_8UC1, the frame's luma; restored_bgr: CV_8UC3 of its size;
  // noise: the raw luma's model (index 0), valid; gain_cells: the
  // restoration's luma gain per cell (CV_32F of detail_snr_cells' size), or
  // empty for none known. Returns the tracker's CV_8UC1 image (a new
  // buffer). Stateful: feed frames in sequence order. Throws Error on a type
  // or size mismatch.
  cv::Mat make(const cv::Mat& raw_luma, const cv::Mat& restored_bgr, const NoiseModel& noise,
               const cv::Mat& gain_cells = cv::Mat());
  // The running cell weights of the restored luminance (CV_32F; empty before
  // the first frame).
  const cv::Mat& weights() const { return w_; }

 private:
  TrackSnrOptions o_;
  cv::Mat w_;
};

}  // namespace seamesh
