#pragma once
// Gradient-based subpixel refinement of a disparity map (a 1-D Lucas-Kanade
// step per pixel over a window): the right image is warped by the current
// disparity, and the residual against the left image, projected on the left
// image's horizontal gradient, gives the correction. It removes the bias of
// SGBM's parabola fit towards whole pixels, and the quantisation of a
// disparity matched at reduced resolution.
#include <opencv2/core.hpp>

namespace seamesh {

struct SubpixelRefineOptions {
  int window = 9;      // window side, px (odd)
  int iterations = 2;  // warp-and-solve steps
  double max_step_px = 1.0;  // largest total change; larger corrections are not applied
};

// left, right: CV_8UC1 rectified grey images of one size; disparity_px:
// CV_32F of that size, NaN = none (left x matches right x - d). Returns the
// refined map (NaN where the input is NaN). Throws Error on a mismatch.
cv::Mat refine_disparity_subpixel(const cv::Mat& left, const cv::Mat& right, const cv::Mat& disparity_px,
                                  const SubpixelRefineOptions& o);

}  // namespace seamesh
