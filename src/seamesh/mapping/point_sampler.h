#pragma once
// Point sampling for the mesh (paper: "Point Sampling"): Shi-Tomasi
// (good-features-to-track) corners spread evenly over the image, away from
// points that are already there, each with a robust depth.
#include <Eigen/Core>
#include <optional>
#include <opencv2/core.hpp>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/mapping/mapping_options.h"

namespace seamesh {

// The per-frame image analysis the sampler and the texture scorer share.
struct CornerImage {
  cv::Mat gray;       // the grey image (CV_8U, full resolution) the response was computed from
  cv::Mat response;   // CV_32F min-eigenvalue response at 1/scale resolution
  int scale = 1;      // full-resolution pixels per response pixel
  double max_response = 0.0;
  double sharpness = 0.0;  // mean |Laplacian| of the (downsampled) grey image, >= 0
};

// Computes the corner response of a BGR8 or grey 8-bit image. Throws
// seamesh::Error on an empty image or another type.
CornerImage compute_corner_image(const cv::Mat& image, const MappingOptions& options);

// cv::cornerMinEigenVal(gray, response, 3, 3) with its maximum, and the mean
// |4-neighbour Laplacian| (cv::Laplacian, ksize 1), in one pass (the
// default gftt_block_size; cheaper than OpenCV's three separate passes over a
// 3-channel covariance image). Borders as
// OpenCV's default (reflect-101); equal to OpenCV's up to float rounding.
// Throws seamesh::Error unless gray is CV_8UC1 of at least 2x2.
void corner_min_eigen_3x3(const cv::Mat& gray, cv::Mat& response, double* max_response, double* sharpness);

// Selects corners, strongest first, with at most options.gftt_max_points,
// response >= gftt_quality * max_response, pairwise at least
// gftt_min_distance_px apart and at least min_dist_to_projected_px from every
// point of `occupied_px` (raw-image pixels of the projected window vertices).
// One candidate per grid cell of gftt_min_distance_px keeps them spread over
// the image. Then, unless fill_spacing_px is 0, areas without corners get
// fill points (the strongest pixel of each cell), fill_spacing_px from every
// point and at least min_dist_to_projected_px from occupied ones.
// With options.sample_silhouettes and the depth image (depth_m, and
// occupied_z: the occupied points' depths), the near side of each depth edge
// gets points too (after the corners, before the fill), and an occupied point
// does not keep away a point whose measured depth lies in front of it by the
// occlusion margin (a box top in front of the seabed's vertices).
// Returns raw-image pixel positions (full resolution), corners first.
std::vector<Eigen::Vector2d> select_corners(const CornerImage& corners, const std::vector<Eigen::Vector2d>& occupied_px,
                                            const MappingOptions& options,
                                            const std::vector<double>* occupied_z = nullptr,
                                            const cv::Mat* depth_m = nullptr);

enum class DepthVerdict { kOk, kInvalid, kEdge };

// Robust depth at raw pixel `px`: the median of the valid values (finite, in
// [min_depth_m, max_depth_m]) of a (2r+1)^2 window. kInvalid when fewer than
// depth_min_valid_fraction of the window is valid; kEdge when the spread of
// the valid values exceeds depth_edge_abs_m + depth_edge_rel * median (a
// depth discontinuity, where the median may lie between two surfaces).
DepthVerdict robust_depth(const cv::Mat& depth_m, const Eigen::Vector2d& px, const MappingOptions& options,
                          double* depth_out);

// robust_depth, except at a depth edge with options.sample_silhouettes: there
// the near surface (the window's values within the edge spread of the
// smallest) gives the depth, their median, and *px moves to their mean
// pixel, when they are at least 30 % of the window (not a few flying pixels).
DepthVerdict foreground_depth(const cv::Mat& depth_m, Eigen::Vector2d* px, const MappingOptions& options,
                              double* depth_out);

}  // namespace seamesh
