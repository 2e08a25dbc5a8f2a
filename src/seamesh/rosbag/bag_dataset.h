#pragma once
// ROS 1 bags as a seamesh Dataset: colour and depth topics associated by
// header stamp like the TUM layout, decoded lazily one frame at a time (the
// bag's index is read at open, no image is extracted to disk). The camera
// comes from a CameraInfo topic, the ground truth from a pose, odometry or
// /tf topic. The interface is ROS-free; ROS stays in the .cc files.
#include <memory>
#include <string>
#include <vector>

#include "seamesh/io/dataset.h"

namespace seamesh {

struct BagTopic {
  std::string name, type;  // "/camera/rgb/image_color", "sensor_msgs/Image"
  size_t count = 0;
  double first_s = 0, last_s = 0;  // bag (record) times of the first and last message
  double rate_hz() const { return count > 1 && last_s > first_s ? (count - 1) / (last_s - first_s) : 0.0; }
};

// The topics a run reads; empty = none (camera_info, gt only).
struct BagTopicChoice {
  std::string rgb, depth, right, camera_info, gt;  // depth may be empty when right is not
};

// Picks the topics: the ones given in `o` (Dataset.*_topic), each checked to
// exist with a usable type, else guessed from names and types (colour: an
// image topic named rgb, color, image_color or left; depth: one named depth;
// right (a stereo pair; guessed only when there is no depth): one named right;
// camera info: the CameraInfo beside the colour topic; ground truth: a
// PoseStamped or Odometry topic, else /tf). Throws IoError naming the bag
// `path` and the topic when a given topic is missing or of the wrong type, or
// when no colour or depth topic can be found (listing the image topics).
BagTopicChoice choose_bag_topics(const std::string& path, const std::vector<BagTopic>& topics,
                                 const DatasetOptions& o);

struct BagInfo {
  std::string path;
  double start_s = 0, duration_s = 0;
  size_t messages = 0;
  std::vector<BagTopic> topics;  // sorted by name
  BagTopicChoice chosen;
  std::string choice_error;  // why no choice could be made (then `chosen` is partial)
  std::string tf_pair;       // ground truth from /tf: "parent -> child"
};

// Reads a bag's index (and its /tf messages when they give the ground
// truth). Throws IoError naming the file when it is missing or not a bag.
BagInfo describe_bag(const std::string& path, const DatasetOptions& o = {});
// The table `seamesh bag info` prints.
std::string format_bag_info(const BagInfo& info);

// Opens a bag as a Dataset (format "bag"). Throws IoError naming the file or
// the topic: unreadable bag, missing topic, no associated frames, a
// CameraInfo without calibration. A wrong encoding is found at the first
// load() (open_dataset loads frame 0), with the topic and encoding named.
std::unique_ptr<Dataset> open_bag_dataset(const std::string& path, const DatasetOptions& o);

// Registers open_bag_dataset with open_dataset for `.bag` files and
// Dataset.format bag. Idempotent.
void register_bag_reader();

}  // namespace seamesh
