#pragma once
// Loading colour and depth images with checks.
#include <opencv2/core.hpp>
#include <string>

namespace seamesh {

// Reads a colour image as CV_8UC3 BGR (greyscale is expanded; 16-bit is
// scaled to 8-bit). Throws IoError naming the file when it is missing,
// unreadable or empty.
cv::Mat load_color_image(const std::string& path);

// Reads a depth image and returns metres as CV_32FC1 with NaN for no depth.
// Single-channel 16-bit unsigned images are divided by `depth_factor` (raw
// value per metre), 0 meaning no depth. Single-channel float images
// (TIFF/EXR, 32- or 64-bit) are metres already; 0, negative and non-finite
// values become NaN. Any other pixel type (8-bit, colour, signed) throws
// IoError naming the file and its type, as does a missing or unreadable file.
cv::Mat load_depth_image(const std::string& path, double depth_factor);

// The inverse of load_depth_image's 16-bit branch: metres (CV_32FC1; NaN,
// 0 and negative are no depth) to CV_16U at `depth_factor` raw values per
// metre, rounded, 0 for no depth. A depth beyond 16 bits at that factor is
// written as 0 too (no depth rather than a wrong one), and counted in
// `overflow` when given. Throws Error for another pixel type or a factor
// that is not positive.
cv::Mat depth_to_u16(const cv::Mat& depth_m, double depth_factor, size_t* overflow = nullptr);

// Median of the finite depths, or NaN when there are none.
double median_depth_m(const cv::Mat& depth_m);

}  // namespace seamesh
