#pragma once
// Stereo calibration and rectification. ORB-SLAM2's stereo settings
// (LEFT.* / RIGHT.*: height, width, D, K, R, P, as in its Examples/Stereo/
// EuRoC.yaml) and OpenCV's stereo calibration YAML (the output of
// stereoCalibrate / stereoRectify: K1|M1, D1, K2|M2, D2, R, T, optionally
// R1 R2 P1 P2) give the same thing: per camera the raw intrinsics K, D and
// the rectifying rotation R and projection P. The rectified left camera is
// P_left's intrinsics with no distortion, and bf = -P_right(0, 3).
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/option_table.h"
#include "seamesh/core/settings.h"

namespace seamesh {

struct StereoCameraCalibration {
  cv::Mat K, D, R, P;  // CV_64F: 3x3, 1xN (N = 4, 5, 8, 12 or 14), 3x3, 3x4
};

struct StereoCalibration {
  cv::Size size;  // raw image size, both cameras
  StereoCameraCalibration left, right;
  // The rectified left camera (P_left; no distortion).
  PinholeCamera rectified_camera() const;
  // Baseline x fx of the rectified pair, px m.
  double bf() const;
};

// The pair from ORB-SLAM2's LEFT.* / RIGHT.* keys, or nullopt when
// LEFT.K is absent (an already rectified pair). Throws SettingsError naming
// the key when one is missing or of the wrong shape.
std::optional<StereoCalibration> read_orbslam_stereo_calibration(const Settings& s);

// OpenCV stereo calibration YAML (see above); `size` is the images' size,
// used when the file has no image_width / image_height. Rectifies with
// cv::stereoRectify (zero disparity at infinity, no black border) when the
// file has no R1 R2 P1 P2. Throws IoError naming the file and the key.
StereoCalibration read_opencv_stereo_calibration(const std::string& path, cv::Size size);

// EuRoC MAV's own calibration of a stereo folder: ROOT/cam0/sensor.yaml and
// ROOT/cam1/sensor.yaml (T_BS, the camera in the body frame; resolution;
// pinhole intrinsics fu fv cu cv; radial-tangential distortion k1 k2 p1 p2),
// rectified as read_opencv_stereo_calibration does without R1..P2, with
// cam0 on the left. nullopt when either file is absent. Throws IoError
// naming the file and the key when one is missing or malformed, for another
// camera or distortion model, or when the two resolutions differ.
std::optional<StereoCalibration> read_euroc_stereo_calibration(const std::string& root);

// The LEFT.* / RIGHT.* keys' declarations, for `seamesh settings`.
std::vector<OptionDoc> stereo_calibration_option_docs();

// Undistortion and rectification maps of both cameras, computed once.
class StereoRectifier {
 public:
  explicit StereoRectifier(const StereoCalibration& c);
  // Rectified copies of a raw pair (BGR8 or grey, both of the calibration's
  // size). Throws Error naming the size when it does not match.
  void rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat* left_rect, cv::Mat* right_rect) const;

 private:
  cv::Size size_;
  cv::Mat lx_, ly_, rx_, ry_;
};

}  // namespace seamesh
