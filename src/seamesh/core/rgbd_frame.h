#pragma once
// One RGB-D frame as the readers deliver it.
#include <opencv2/core.hpp>
#include <string>

namespace seamesh {

struct RgbdFrame {
  int index = -1;         // position in the sequence, from 0
  double stamp_s = 0.0;   // timestamp of the colour image, seconds
  // Timestamp of the depth image, seconds. Kinect-style sensors capture the
  // two a few milliseconds apart; equal to stamp_s where the format has one
  // stamp.
  double depth_stamp_s = 0.0;
  cv::Mat color;          // CV_8UC3, BGR (OpenCV order), raw (distorted) image
  cv::Mat depth_m;        // CV_32FC1, metres along the optical axis, NaN = no depth,
                          // registered to `color` pixel for pixel
  // Stereo datasets: the right image (CV_8UC3, raw like `color`), empty
  // otherwise. depth_m is then the dataset's ground truth when it has one,
  // all NaN when not; the pipeline computes depth from the pair
  // (stereo/stereo_depth.h).
  cv::Mat right;
  std::string color_path; // source files, for error messages
  std::string depth_path; // empty when the dataset has no depth
  std::string right_path;

  // "frame 12 (rgb/123.png)" for messages.
  std::string name() const { return "frame " + std::to_string(index) + " (" + color_path + ")"; }
};

}  // namespace seamesh
