#pragma once
// Diagnostics of one rendered view against the real frame (`seamesh eval
// map`): where the valid-depth pixels that the mesh does not cover lie, and
// where the colour error of the covered ones sits. Pure functions of the
// undistorted real depth, the render and its masks.
#include <array>
#include <cstddef>
#include <opencv2/core.hpp>
#include <string>

#include "seamesh/core/camera.h"

namespace seamesh {

// Why a valid-depth pixel may be uncovered, tested in this order (the first
// that holds names it).
enum class UncoveredKind : int {
  kBorder = 0,   // within border_px of the image's edge (or of the undistorted image's empty corners)
  kDepthHole,    // within near_px of a pixel without valid depth
  kDepthEdge,    // within near_px of a depth discontinuity
  kOblique,      // the surface is seen at a grazing angle (|cos| under oblique_cos)
  kFar,          // deeper than far_m
  kOther,        // none of those: inside a surface seen frontally, with depth around
  kCount
};
const char* uncovered_kind_name(UncoveredKind k);

struct UncoveredOptions {
  int border_px = 12;          // about a sampling cell (gftt_min_distance_px) and the depth window
  int near_px = 4;             // how far a hole or an edge reaches
  double edge_abs_m = 0.02;    // a depth discontinuity: neighbours 2 px apart differ by more than abs + rel x depth
  double edge_rel = 0.03;
  double oblique_cos = 0.26;   // about 75 degrees between the view ray and the surface normal
  double far_m = 3.0;
  int small_region_px = 64;    // an uncovered 8-connected region this small is a crack or a pinhole
};

struct UncoveredBreakdown {
  size_t valid = 0;       // valid-depth pixels (depth in [0.1, 10] m)
  size_t uncovered = 0;   // of those, not covered by the render
  std::array<size_t, static_cast<size_t>(UncoveredKind::kCount)> by_kind{};
  size_t in_small_regions = 0;  // uncovered pixels in regions of at most small_region_px pixels
  void add(const UncoveredBreakdown& o);  // sums over views
};

// Classifies the uncovered valid-depth pixels of a view. depth_m: the real
// depth, undistorted (CV_32F, NaN or 0 = none); covered: the render's mask
// (CV_8U, non-zero = covered); inside: where the undistorted image holds real
// pixels (CV_8U, non-zero; empty = the whole image); camera: its ideal pinhole
// (for the view rays). When kinds_out is given it receives a CV_8U image of
// 255 (covered or no valid depth) or the UncoveredKind of each uncovered
// pixel. Throws seamesh::Error when the sizes or types differ.
UncoveredBreakdown classify_uncovered(const cv::Mat& depth_m, const cv::Mat& covered, const cv::Mat& inside,
                                      const PinholeCamera& camera, const UncoveredOptions& options,
                                      cv::Mat* kinds_out = nullptr);

// Where the squared colour error of the covered pixels sits.
enum class ErrorZone : int {
  kOutline = 0,  // a covered pixel with an uncovered 8-neighbour (it mixes the surface with what lies beside it)
  kDepthEdge,    // within UncoveredOptions::near_px of a real depth discontinuity (geometry misplaced there shows)
  kFaceEdge,     // a face boundary runs through its 3x3 neighbourhood (patch seams, blending)
  kInterior,     // inside one face
  kCount
};
const char* error_zone_name(ErrorZone z);

struct ErrorSplit {
  std::array<size_t, static_cast<size_t>(ErrorZone::kCount)> pixels{};
  std::array<double, static_cast<size_t>(ErrorZone::kCount)> sum_sq{};  // over the pixels and 3 channels, grey levels^2
  // PSNR of the zone's pixels (dB; NaN without pixels).
  double psnr_db(ErrorZone z) const;
  // Share of all the squared error that lies in the zone, in [0, 1].
  double error_share(ErrorZone z) const;
  void add(const ErrorSplit& o);  // sums over views
};

// Splits the colour error of the pixels in `mask` (covered and inside the
// real image; CV_8U) between the zones above. render, real: CV_8UC3;
// face_id: the render's CV_32S face index (-1 none); depth_m as above.
// Throws seamesh::Error when the sizes or types differ.
ErrorSplit split_colour_error(const cv::Mat& render, const cv::Mat& real, const cv::Mat& mask, const cv::Mat& covered,
                              const cv::Mat& face_id, const cv::Mat& depth_m, const UncoveredOptions& options);

// The real image with each uncovered pixel painted by its kind (a fixed
// colour per kind, blended half over the image), for looking at.
cv::Mat paint_uncovered(const cv::Mat& real_bgr, const cv::Mat& kinds);

}  // namespace seamesh
