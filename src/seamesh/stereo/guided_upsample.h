#pragma once
// Edge-aware upsampling of a coarse disparity map, guided by the fine left
// image: where the coarse neighbours of a fine pixel agree (a smooth surface)
// the disparity is interpolated bilinearly; where they disagree (a depth
// edge) the pixel takes the neighbour whose grey level is most like its own,
// so that edges follow the image instead of being blurred into flying
// pixels, and gets no disparity when no neighbour is alike.
#include <opencv2/core.hpp>

namespace seamesh {

struct GuidedUpsampleOptions {
  int factor = 2;                // fine size = coarse size x factor
  double max_guide_diff = 24.0;  // grey levels: an unlike pixel gets NaN
  // Neighbours agree when their spread is at most max(smooth_px, smooth_rel x disparity), fine px.
  double smooth_px = 1.0;
  double smooth_rel = 0.03;
};

// disp_coarse: CV_32F, NaN = none, in FINE pixels. guide_coarse, guide_fine:
// CV_8UC1, guide_coarse of disp_coarse's size and guide_fine of factor x
// it (coarse pixel (i, j) covers fine pixels [factor i, factor (i + 1))).
// Returns CV_32F of guide_fine's size, NaN = none. Throws Error on a size
// or type mismatch.
cv::Mat upsample_disparity_guided(const cv::Mat& disp_coarse, const cv::Mat& guide_coarse, const cv::Mat& guide_fine,
                                  const GuidedUpsampleOptions& o);

}  // namespace seamesh
