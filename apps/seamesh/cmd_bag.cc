// `seamesh bag info`: what a ROS bag holds and which topics a run would use.
// Built only with ROS (src/seamesh/rosbag/); it also registers the bag reader
// with open_dataset, so `seamesh run BAG` and the other commands read bags.
#include <iostream>

#include "command.h"
#include "seamesh/core/settings.h"
#include "seamesh/io/dataset.h"
#include "seamesh/rosbag/bag_dataset.h"

namespace seamesh::cli {
namespace {

struct BagArgs {
  std::string bag, settings, rgb_topic, depth_topic, right_topic, camera_info_topic, gt_topic;
};

const Registrar kRegistrar(55, [](CLI::App& app) {
  register_bag_reader();
  auto a = std::make_shared<BagArgs>();
  CLI::App* bag = app.add_subcommand("bag", "ROS 1 bags");
  bag->require_subcommand(1);
  CLI::App* info = bag->add_subcommand("info", "List a bag's topics, types, counts and rates, and the topics a run would use");
  info->add_option("BAG", a->bag, "ROS 1 bag file")->required();
  info->add_option("--settings", a->settings, "Settings file (its Dataset.*_topic keys)");
  info->add_option("--rgb-topic", a->rgb_topic, "Colour topic (overrides Dataset.rgb_topic)");
  info->add_option("--depth-topic", a->depth_topic, "Depth topic (overrides Dataset.depth_topic)");
  info->add_option("--right-topic", a->right_topic, "Stereo: the right image topic (overrides Dataset.right_topic)");
  info->add_option("--camera-info-topic", a->camera_info_topic, "CameraInfo topic (overrides Dataset.camera_info_topic)");
  info->add_option("--gt-topic", a->gt_topic, "Ground-truth topic (overrides Dataset.gt_topic)");
  info->callback([a] {
    Settings s = a->settings.empty() ? Settings() : Settings::load(a->settings);
    if (!a->rgb_topic.empty()) s.set("Dataset.rgb_topic", a->rgb_topic);
    if (!a->depth_topic.empty()) s.set("Dataset.depth_topic", a->depth_topic);
    if (!a->right_topic.empty()) s.set("Dataset.right_topic", a->right_topic);
    if (!a->camera_info_topic.empty()) s.set("Dataset.camera_info_topic", a->camera_info_topic);
    if (!a->gt_topic.empty()) s.set("Dataset.gt_topic", a->gt_topic);
    std::cout << format_bag_info(describe_bag(a->bag, read_dataset_options(s)));
  });
});

}  // namespace
}  // namespace seamesh::cli
