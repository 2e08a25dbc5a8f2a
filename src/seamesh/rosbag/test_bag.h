#pragma once
// Writes a dataset as a ROS 1 bag in TUM RGB-D's own bag topic layout, for
// tests and benchmarks of the bag reader and the node.
#include <string>

#include "seamesh/core/camera.h"
#include "seamesh/io/dataset.h"

namespace seamesh {

struct TestBagOptions {
  size_t frames = 0;                 // the first N frames; 0 = all
  std::string rgb_encoding = "rgb8";  // rgb8, bgr8, mono8, or "jpeg" / "png" (CompressedImage)
  // 32FC1 (metres: the exact floats the reader returns), 16UC1 (mm), or
  // "compressedDepth" (16UC1 png in image_transport's format).
  // "none": no depth topic (a stereo bag).
  std::string depth_encoding = "32FC1";
  bool camera_info = true;  // /camera/rgb/camera_info
  bool tf = true;           // /tf: world -> openni_rgb_optical_frame from the ground truth
};

// Topics: /camera/rgb/image_color, /camera/depth/image, /camera/rgb/camera_info,
// /tf, and /camera/right/image_color (rgb_encoding) for frames with a right
// image; every message's bag time is its header stamp. /tf also carries a
// second, less frequent pair (openni_camera -> openni_rgb_frame), as TUM's
// bags do. Throws IoError naming `bag_path` when it cannot be written.
void write_test_bag(const Dataset& ds, const PinholeCamera& camera, const std::string& bag_path,
                    const TestBagOptions& o = {});

}  // namespace seamesh
