#pragma once
// Subpixel disparity from a full-resolution block-matching cost: around a
// coarse disparity map (SGBM's, upsampled), the cost of a square window is
// evaluated at whole disparities near it, and the minimum of the cost curve
// is fitted through the best whole disparity and its two neighbours. The sum
// of squared differences is, for an image that is locally linear, a parabola
// in the disparity whatever the noise, so its parabola fit is not biased
// towards whole pixels; the sum of absolute differences is a V, fitted by
// two lines (equiangular), and the noise rounds its tip. The costs come from
// running box sums per tile and disparity (O(1) per pixel and disparity), and
// no image is interpolated.
#include <opencv2/core.hpp>
#include <optional>

namespace seamesh {

enum class BlockCost { kSsd, kSad };

struct BlockSubpixelOptions {
  BlockCost cost = BlockCost::kSsd;
  int window = 13;  // window side, px (odd)
  // Confidence: a pixel whose cost curve says the images change by less than
  // this along x (grey levels per px: the rms gradient for SSD, the mean
  // absolute one for SAD) gets NaN; 0 keeps every pixel.
  double min_slope = 0.0;
  // A fit that moves the disparity by more than this from the input, px, keeps the input: in haze the
  // full-resolution cost is noisier than the matcher that gave the input.
  double max_change_px = 1.0;
  // Gaussian smoothing of both images before the cost, px (0 = none): it lowers the noise and makes the
  // images more nearly linear over a pixel, without moving anything.
  double smooth_sigma_px = 1.0;
};

// The offset of the minimum of a V sampled at -1, 0, +1 with costs cm, c0,
// cp, from two lines of opposite slope, the steeper side setting the slope.
// nullopt when the samples are not V-shaped (c0 is not below the larger
// side) or the minimum lies beyond a neighbour.
std::optional<double> equiangular_offset(double cm, double c0, double cp);

// The offset of the vertex of the parabola through (-1, cm), (0, c0), (1,
// cp); nullopt when it does not open upwards or the vertex lies beyond a
// neighbour.
std::optional<double> parabola_offset(double cm, double c0, double cp);

// left, right: CV_8UC1 rectified grey images of one size; disparity_px:
// CV_32F of that size, NaN = none (left x matches right x - d). The cost is
// evaluated at the five whole disparities nearest to each input value and
// fitted around the best of the middle three, so an input up to about a
// pixel off (max_change_px) is corrected. Returns the refined map: NaN where the input is
// NaN or the curve is flat (min_slope); the input value where the window
// leaves either image or the curve has no minimum there. Throws Error on a
// type or size mismatch or an even window.
cv::Mat refine_disparity_block(const cv::Mat& left, const cv::Mat& right, const cv::Mat& disparity_px,
                               const BlockSubpixelOptions& o);

}  // namespace seamesh
