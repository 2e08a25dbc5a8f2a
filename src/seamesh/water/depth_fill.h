#pragma once
// The invalid-depth rule shared by the degradation and the physical enhancer.
#include <opencv2/core.hpp>

namespace seamesh {

// True for a usable depth: finite and > 0 (TUM and FLSea mark holes with 0,
// seamesh readers with NaN).
inline bool depth_valid(float d) { return d > 0.f && d < 1e30f; }

// Returns a CV_32F copy of depth_m where every invalid pixel holds the
// push-pull fill of its valid neighbours: the valid-weighted mean at the
// finest pyramid level (halving each time, INTER_AREA) that has support
// there. Valid pixels are unchanged. When no pixel is valid, every pixel is
// fallback_m.
cv::Mat fill_invalid_depth(const cv::Mat& depth_m, float fallback_m);

}  // namespace seamesh
