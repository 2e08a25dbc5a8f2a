#include "seamesh/rosbag/test_bag.h"

#include <fmt/format.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <tf2_msgs/TFMessage.h>

#include <cstring>
#include <opencv2/imgcodecs.hpp>

#include "seamesh/core/error.h"
#include "seamesh/io/depth_image.h"
#include "seamesh/rosbag/ros_image.h"

namespace seamesh {
namespace {

constexpr const char* kRgbTopic = "/camera/rgb/image_color";
constexpr const char* kDepthTopic = "/camera/depth/image";
constexpr const char* kRightTopic = "/camera/right/image_color";
constexpr const char* kInfoTopic = "/camera/rgb/camera_info";
constexpr const char* kOptical = "openni_rgb_optical_frame";

sensor_msgs::CompressedImage compressed(const cv::Mat& img, const std::string& ext, const std::string& format,
                                        const std::string& frame_id, double stamp_s, size_t header_bytes = 0) {
  sensor_msgs::CompressedImage msg;
  msg.header.frame_id = frame_id;
  msg.header.stamp = ros::Time(stamp_s);
  msg.format = format;
  std::vector<uchar> buf;
  if (!cv::imencode(ext, img, buf)) throw Error(fmt::format("cannot encode a {} test image", ext));
  msg.data.assign(header_bytes, 0);
  msg.data.insert(msg.data.end(), buf.begin(), buf.end());
  return msg;
}

cv::Mat depth_mm(const cv::Mat& depth_m) { return depth_to_u16(depth_m, 1000.0); }

geometry_msgs::TransformStamped transform(const std::string& parent, const std::string& child, double stamp_s,
                                          const Pose& T) {
  geometry_msgs::TransformStamped t;
  t.header.frame_id = parent;
  t.header.stamp = ros::Time(stamp_s);
  t.child_frame_id = child;
  const Eigen::Quaterniond q(T.linear());
  t.transform.translation.x = T.translation().x();
  t.transform.translation.y = T.translation().y();
  t.transform.translation.z = T.translation().z();
  t.transform.rotation.x = q.x(), t.transform.rotation.y = q.y(), t.transform.rotation.z = q.z();
  t.transform.rotation.w = q.w();
  return t;
}

void write_frame(rosbag::Bag& bag, const RgbdFrame& f, const TestBagOptions& o) {
  const ros::Time t_rgb(f.stamp_s), t_depth(f.depth_stamp_s);
  if (o.rgb_encoding == "jpeg" || o.rgb_encoding == "png")
    bag.write(kRgbTopic, t_rgb, compressed(f.color, "." + o.rgb_encoding, "bgr8; " + o.rgb_encoding + " compressed bgr8",
                                           kOptical, f.stamp_s));
  else bag.write(kRgbTopic, t_rgb, ros_io::image_from_bgr(f.color, o.rgb_encoding, kOptical, f.stamp_s));
  if (!f.right.empty()) {
    if (o.rgb_encoding == "jpeg" || o.rgb_encoding == "png")
      bag.write(kRightTopic, t_rgb, compressed(f.right, "." + o.rgb_encoding, "bgr8; " + o.rgb_encoding + " compressed bgr8",
                                               kOptical, f.stamp_s));
    else bag.write(kRightTopic, t_rgb, ros_io::image_from_bgr(f.right, o.rgb_encoding, kOptical, f.stamp_s));
  }
  if (o.depth_encoding == "none") {
  } else if (o.depth_encoding == "32FC1") {
    bag.write(kDepthTopic, t_depth, ros_io::image_from_depth_m(f.depth_m, kOptical, f.depth_stamp_s));
  } else if (o.depth_encoding == "16UC1") {
    sensor_msgs::Image msg = ros_io::image_from_depth_m(f.depth_m, kOptical, f.depth_stamp_s);
    const cv::Mat mm = depth_mm(f.depth_m);
    msg.encoding = "16UC1";
    msg.step = mm.cols * 2;
    msg.data.assign(mm.data, mm.data + mm.total() * 2);
    bag.write(kDepthTopic, t_depth, msg);
  } else if (o.depth_encoding == "compressedDepth") {
    // image_transport's header: format 0, no quantisation for 16UC1.
    bag.write(kDepthTopic, t_depth,
              compressed(depth_mm(f.depth_m), ".png", "16UC1; compressedDepth", kOptical, f.depth_stamp_s, 12));
  } else {
    throw Error(fmt::format("write_test_bag: unknown depth encoding '{}'", o.depth_encoding));
  }
}

}  // namespace

void write_test_bag(const Dataset& ds, const PinholeCamera& cam, const std::string& bag_path, const TestBagOptions& o) {
  rosbag::Bag bag;
  try {
    bag.open(bag_path, rosbag::bagmode::Write);
  } catch (const rosbag::BagException& e) {
    throw IoError(fmt::format("cannot write bag '{}': {}", bag_path, e.what()));
  }
  const size_t n = o.frames ? std::min(o.frames, ds.size()) : ds.size();
  for (size_t i = 0; i < n; ++i) {
    const RgbdFrame f = ds.load(i);
    write_frame(bag, f, o);
    if (o.camera_info) {
      sensor_msgs::CameraInfo info;
      info.header.frame_id = kOptical;
      info.header.stamp = ros::Time(f.stamp_s);
      info.width = cam.width();
      info.height = cam.height();
      info.distortion_model = "plumb_bob";
      info.D.assign(cam.distortion().begin(), cam.distortion().end());
      info.K = {cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1};
      info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
      info.P = {cam.fx(), 0, cam.cx(), 0, 0, cam.fy(), cam.cy(), 0, 0, 0, 1, 0};
      bag.write(kInfoTopic, ros::Time(f.stamp_s), info);
    }
    if (o.tf && i % 3 == 0) {
      // The rigid mount of TUM's bags, less frequent than the ground truth.
      tf2_msgs::TFMessage mount;
      mount.transforms.push_back(transform("openni_camera", "openni_rgb_frame", f.stamp_s, Pose::Identity()));
      bag.write("/tf", ros::Time(f.stamp_s), mount);
    }
  }
  const std::optional<Trajectory> gt = ds.ground_truth();
  if (o.tf && gt && n > 0) {
    const double t_end = ds.stamp_s(n - 1) + 0.1;
    for (const StampedPose& p : *gt) {
      if (p.stamp_s > t_end) break;
      tf2_msgs::TFMessage msg;
      msg.transforms.push_back(transform("world", kOptical, p.stamp_s, p.T_world_cam));
      bag.write("/tf", ros::Time(p.stamp_s), msg);
    }
  }
  bag.close();
}

}  // namespace seamesh
