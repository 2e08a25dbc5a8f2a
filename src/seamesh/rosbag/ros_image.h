#pragma once
// ROS image and camera messages -> seamesh's frame conventions. Shared by the
// bag reader and the node; the one place that knows ROS encodings.
#include <opencv2/core.hpp>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <string>

#include "seamesh/core/camera.h"

namespace seamesh::ros_io {

// Colour as CV_8UC3 BGR from rgb8, bgr8, rgba8, bgra8 or mono8. Throws IoError
// naming `topic` and the encoding for any other encoding or a malformed message.
cv::Mat color_from_image(const sensor_msgs::Image& msg, const std::string& topic);
// Depth as CV_32FC1 metres, NaN = no depth: 16UC1 (mono16) in millimetres,
// 32FC1 in metres (0, negative, non-finite -> NaN). Throws IoError naming
// `topic` and the encoding for any other.
cv::Mat depth_from_image(const sensor_msgs::Image& msg, const std::string& topic);
// A jpeg or png CompressedImage, as BGR8. Throws IoError naming `topic`.
cv::Mat color_from_compressed(const sensor_msgs::CompressedImage& msg, const std::string& topic);
// compressedDepth (image_transport's compressed_depth plugin: a 12-byte header,
// then a PNG of 16UC1 millimetres or of 32FC1 quantised inverse depth), or a
// plain 16-bit png in millimetres. Throws IoError naming `topic`.
cv::Mat depth_from_compressed(const sensor_msgs::CompressedImage& msg, const std::string& topic);

// The camera of a CameraInfo: K, size and plumb_bob / rational_polynomial's
// first five coefficients. Throws IoError naming `topic` when K is zero or
// the distortion model is one seamesh does not model.
PinholeCamera camera_from_info(const sensor_msgs::CameraInfo& msg, const std::string& topic);

// Depth in metres as a 32FC1 Image message (NaN kept), and BGR8 as rgb8:
// used by the test-bag writer and the node's outputs.
sensor_msgs::Image image_from_depth_m(const cv::Mat& depth_m, const std::string& frame_id, double stamp_s);
sensor_msgs::Image image_from_bgr(const cv::Mat& bgr, const std::string& encoding, const std::string& frame_id,
                                  double stamp_s);

}  // namespace seamesh::ros_io
