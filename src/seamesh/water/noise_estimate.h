#pragma once
// Sensor noise of an 8-bit colour image, estimated from the image itself
// (no knowledge of how it was made): the Poisson-Gaussian model of raw
// sensors (Foi et al., IEEE TIP 2008), per channel,
//     var_c(I) = a_c * I + b_c     (DN^2 at mean level I DN),
// shot noise (a) plus read and quantisation noise (b).
//
// Used by the physical enhancer on the luma of its frames (the noise the
// inversion amplifies), never with the degradation's parameters.
//
// Method: on a lattice of every stride-th pixel, Immerkaer's (CVIU 1996)
// 3x3 operator [1 -2 1; -2 4 -2; 1 -2 1] cancels constant and linear image
// content and leaves 36 var of white noise. Samples are binned by their
// 3x3 mean (16 levels of 16 DN). Per bin the noise is read from the first
// quartile of |response| (a half-normal's quartile is 0.3186 sigma), which
// texture and edges, contaminating upwards only, bias less than the mean
// or the median; the quartile is interpolated in the integer histogram.
// a and b are then fitted by least squares over the bins (weights: sample
// counts), constrained to a, b >= 0. Bins near 0 or 255 (clipped noise)
// are skipped.
#include <array>

#include <opencv2/core.hpp>

namespace seamesh {

struct NoiseModel {
  // Per channel: RGB order for a colour image, index 0 for a grey one.
  std::array<double, 3> a{0, 0, 0};  // DN^2 per DN
  std::array<double, 3> b{0, 0, 0};  // DN^2
  bool valid = false;
  // Noise variance of channel c (RGB) at level I (DN).
  double var(int c, double I) const { return a[c] * I + b[c]; }
};

struct NoiseEstimateOptions {
  // Lattice step in pixels (4: 160x120 samples of a VGA frame).
  int stride = 4;
  // Least samples for a level bin to count.
  int min_bin_samples = 40;
  void check() const;
};

// img: CV_8UC3 (BGR) or CV_8UC1; valid=false when it is smaller than 3x3 or
// no level bin of any channel has enough samples (a channel without one
// reads a = b = 0). Throws Error on an empty image or another type.
NoiseModel estimate_noise(const cv::Mat& img, const NoiseEstimateOptions& o = {});

}  // namespace seamesh
