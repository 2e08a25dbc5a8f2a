// seamesh_node: the seamesh pipeline as a ROS 1 node (README "Running on a
// vehicle"). The ROS layer is this file; the pipeline is run_pipeline_live,
// in real-time mode with its bounded, drop-oldest queues.
//
// Subscribes   rgb/image, depth/image (sensor_msgs/Image, synchronised by
//              stamp), or with ~transport compressed rgb/image/compressed and
//              depth/image/compressedDepth (sensor_msgs/CompressedImage: jpeg
//              or png colour, compressedDepth or png depth, as image_transport
//              publishes them); rgb/camera_info (the camera when ~settings has none)
// Publishes    ~odometry (nav_msgs/Odometry), tf map -> camera, ~keyframes
//              (nav_msgs/Path), ~mesh (visualization_msgs/MarkerArray: a
//              TRIANGLE_LIST marker with vertex colours per block of the mesh,
//              only the blocks that changed; all of them to a new subscriber),
//              ~enhanced (sensor_msgs/Image)
// Services     ~save_map (std_srvs/Trigger): the output folder of `seamesh run`
// Parameters   ~settings (file), ~out (folder), ~map_frame ("map"),
//              ~camera_frame ("camera"), ~mesh_period_s (1.0),
//              ~mesh_block_m (2.0: the side of a mesh block, metres),
//              ~camera_info_timeout_s (30), ~latency_csv (optional file),
//              ~enhance (overrides Enhance.method, as `seamesh run --enhance`),
//              ~subscriber_queue (10: images roscpp holds per topic before it
//              drops the oldest, and the synchroniser's queue),
//              ~transport ("raw" or "compressed": which topics and types above)
#include <geometry_msgs/TransformStamped.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/synchronizer.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <ros/topic.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <spdlog/spdlog.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/transform_broadcaster.h>
#include <visualization_msgs/Marker.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <fstream>
#include <iostream>
#include <map>
#include <type_traits>

#include "seamesh/core/heap_tuning.h"
#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/core/mesh.h"
#include "seamesh/core/mesh_blocks.h"
#include "seamesh/core/stats.h"
#include "seamesh/mapping/mesh_mapper.h"
#include "seamesh/pipeline/pipeline.h"
#include "seamesh/rosbag/ros_image.h"
#include "seamesh/water/enhancer.h"

namespace seamesh {
namespace {

using Clock = std::chrono::steady_clock;
using ImageMsg = sensor_msgs::Image;
using CompressedMsg = sensor_msgs::CompressedImage;
using SyncPolicy = message_filters::sync_policies::ApproximateTime<ImageMsg, ImageMsg>;
using CompressedSyncPolicy = message_filters::sync_policies::ApproximateTime<CompressedMsg, CompressedMsg>;

// Frames from the ROS callbacks to the pipeline's player. Bounded, drop
// oldest: a callback never waits for the pipeline.
class FrameInbox {
 public:
  explicit FrameInbox(size_t capacity) : capacity_(capacity) {}
  void push(RgbdFrame f) {
    {
      std::lock_guard<std::mutex> lock(m_);
      if (q_.size() >= capacity_) {
        q_.pop_front();
        ++dropped_;
      }
      q_.push_back(std::move(f));
    }
    cv_.notify_one();
  }
  // The next frame, or nullopt once ROS shuts down.
  std::optional<RgbdFrame> pop() {
    std::unique_lock<std::mutex> lock(m_);
    while (q_.empty()) {
      if (!ros::ok()) return std::nullopt;
      cv_.wait_for(lock, std::chrono::milliseconds(100));
    }
    RgbdFrame f = std::move(q_.front());
    q_.pop_front();
    return f;
  }
  size_t dropped() const {
    std::lock_guard<std::mutex> lock(m_);
    return dropped_;
  }

 private:
  size_t capacity_;
  mutable std::mutex m_;
  std::condition_variable cv_;
  std::deque<RgbdFrame> q_;
  size_t dropped_ = 0;
};

geometry_msgs::Pose pose_msg(const Pose& T) {
  geometry_msgs::Pose p;
  const Eigen::Quaterniond q(T.linear());
  p.position.x = T.translation().x(), p.position.y = T.translation().y(), p.position.z = T.translation().z();
  p.orientation.x = q.x(), p.orientation.y = q.y(), p.orientation.z = q.z(), p.orientation.w = q.w();
  return p;
}

constexpr const char* kMeshNamespace = "seamesh_mesh";

// One block of the mesh as a TRIANGLE_LIST marker with per-vertex colours.
visualization_msgs::Marker mesh_marker(const TexturedMesh& mesh, const MeshBlock& block, const std::string& frame,
                                       const ros::Time& stamp) {
  visualization_msgs::Marker m;
  m.header.frame_id = frame;
  m.header.stamp = stamp;
  m.ns = kMeshNamespace;
  m.id = block.id;
  m.type = visualization_msgs::Marker::TRIANGLE_LIST;
  m.action = visualization_msgs::Marker::ADD;
  m.pose.orientation.w = 1.0;
  m.scale.x = m.scale.y = m.scale.z = 1.0;
  m.color.a = 1.0;
  m.points.reserve(block.faces.size() * 3);
  m.colors.reserve(block.faces.size() * 3);
  for (const int fi : block.faces)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3i& f = mesh.faces[fi];
      const Eigen::Vector3f& v = mesh.positions[f[k]];
      geometry_msgs::Point p;
      p.x = v.x(), p.y = v.y(), p.z = v.z();
      m.points.push_back(p);
      std_msgs::ColorRGBA c;
      const auto& rgb = mesh.colors[f[k]];
      c.r = rgb[0] / 255.f, c.g = rgb[1] / 255.f, c.b = rgb[2] / 255.f, c.a = 1.f;
      m.colors.push_back(c);
    }
  return m;
}

class Node {
 public:
  Node() : pnh_("~") {
    std::string settings_path;
    pnh_.param<std::string>("settings", settings_path, "");
    pnh_.param<std::string>("out", out_, "seamesh_out");
    pnh_.param<std::string>("map_frame", map_frame_, "map");
    pnh_.param<std::string>("camera_frame", camera_frame_, "camera");
    pnh_.param("mesh_period_s", mesh_period_s_, 1.0);
    double block_m = 2.0;
    pnh_.param("mesh_block_m", block_m, 2.0);
    if (!(block_m > 0.0))
      throw Error(fmt::format("parameter '{}' is {}; expected a block side > 0 m", pnh_.resolveName("mesh_block_m"),
                              block_m));
    mesh_blocks_ = std::make_unique<MeshBlockDiff>(block_m);
    pnh_.param("camera_info_timeout_s", camera_info_timeout_s_, 30.0);
    pnh_.param<std::string>("latency_csv", latency_csv_, "");
    settings_ = settings_path.empty() ? Settings() : Settings::load(settings_path);
    std::string enhance;
    if (pnh_.getParam("enhance", enhance)) settings_.set("Enhance.method", enhance);
    options_ = read_pipeline_options(settings_);
    inbox_ = std::make_unique<FrameInbox>((size_t)std::max(1, options_.queue_capacity));
    odom_pub_ = pnh_.advertise<nav_msgs::Odometry>("odometry", 100);
    path_pub_ = pnh_.advertise<nav_msgs::Path>("keyframes", 1, true);
    // Not latched: a subscriber that comes later gets every block from
    // on_mesh_subscriber, then the changes.
    mesh_pub_ = pnh_.advertise<visualization_msgs::MarkerArray>(
        "mesh", 4, [this](const ros::SingleSubscriberPublisher& sub) { on_mesh_subscriber(sub); });
    enhanced_pub_ = pnh_.advertise<ImageMsg>("enhanced", 2);
    save_srv_ = pnh_.advertiseService("save_map", &Node::save, this);
    int queue = 10;
    pnh_.param("subscriber_queue", queue, 10);
    queue = std::max(1, queue);
    std::string transport;
    pnh_.param<std::string>("transport", transport, "raw");
    if (transport == "raw") {
      rgb_sub_.subscribe(nh_, "rgb/image", queue);
      depth_sub_.subscribe(nh_, "depth/image", queue);
      rgb_topic_ = rgb_sub_.getTopic();
      depth_topic_ = depth_sub_.getTopic();
      sync_ = std::make_unique<message_filters::Synchronizer<SyncPolicy>>(SyncPolicy(queue), rgb_sub_, depth_sub_);
      sync_->registerCallback(&Node::on_images<sensor_msgs::Image>, this);
    } else if (transport == "compressed") {
      rgb_compressed_sub_.subscribe(nh_, "rgb/image/compressed", queue);
      depth_compressed_sub_.subscribe(nh_, "depth/image/compressedDepth", queue);
      rgb_topic_ = rgb_compressed_sub_.getTopic();
      depth_topic_ = depth_compressed_sub_.getTopic();
      compressed_sync_ = std::make_unique<message_filters::Synchronizer<CompressedSyncPolicy>>(
          CompressedSyncPolicy(queue), rgb_compressed_sub_, depth_compressed_sub_);
      compressed_sync_->registerCallback(&Node::on_images<sensor_msgs::CompressedImage>, this);
    } else {
      throw Error(fmt::format("parameter '{}' is '{}'; expected raw or compressed", pnh_.resolveName("transport"),
                              transport));
    }
    path_.header.frame_id = map_frame_;
  }

  // The camera: Camera.* from the settings, else the first CameraInfo.
  // Throws Error naming the topic when none comes within the timeout.
  PinholeCamera camera() {
    if (has_camera(settings_)) return read_camera(settings_);
    const std::string topic = nh_.resolveName("rgb/camera_info");
    ROS_INFO("seamesh: no camera in the settings; waiting for %s", topic.c_str());
    auto info = ros::topic::waitForMessage<sensor_msgs::CameraInfo>(topic, nh_, ros::Duration(camera_info_timeout_s_));
    if (!info)
      throw Error(fmt::format("no sensor_msgs/CameraInfo on '{}' within {} s, and the settings give no Camera.* "
                              "keys (~settings)",
                              topic, camera_info_timeout_s_));
    return ros_io::camera_from_info(*info, topic);
  }

  int run() {
    camera_ = camera();
    camera_known_ = true;
    spdlog::info("seamesh_node: camera {}; output folder {}", camera_.describe(), out_);
    live_.next_frame = [this] { return inbox_->pop(); };
    live_.on_tracked = [this](const RgbdFrame& f, const cv::Mat& enhanced, const std::optional<Pose>& T,
                              bool keyframe) { publish_pose(f, enhanced, T, keyframe); };
    live_.on_mapped = [this](const MeshMapper& mapper) { publish_mesh(mapper); };
    ROS_INFO("seamesh: waiting for frames on %s and %s", rgb_topic_.c_str(), depth_topic_.c_str());
    const RunSummary r = run_pipeline_live(live_, camera_, settings_, options_, out_);
    std::cout << "seamesh_node: done -> " << r.out_dir << "\n" << format_summary(r);
    report_latency();
    return 0;
  }

 private:
  // One synchronised pair, raw or compressed (~transport), decoded here on
  // the callback's thread: the pipeline's player stands for a camera that
  // delivers decoded images.
  template <class Msg>
  void on_images(const boost::shared_ptr<const Msg>& rgb, const boost::shared_ptr<const Msg>& depth) {
    const Clock::time_point arrival = Clock::now();
    if (!camera_known_) return;  // still waiting for CameraInfo
    RgbdFrame f;
    try {
      if constexpr (std::is_same_v<Msg, sensor_msgs::CompressedImage>) {
        f.color = ros_io::color_from_compressed(*rgb, rgb_topic_);
        f.depth_m = ros_io::depth_from_compressed(*depth, depth_topic_);
      } else {
        f.color = ros_io::color_from_image(*rgb, rgb_topic_);
        f.depth_m = ros_io::depth_from_image(*depth, depth_topic_);
      }
    } catch (const Error& e) {
      ROS_ERROR_THROTTLE(5, "seamesh: frame skipped: %s", e.what());
      return;
    }
    deliver(std::move(f), rgb->header.stamp.toSec(), depth->header.stamp.toSec(), arrival);
  }

  void deliver(RgbdFrame f, double rgb_stamp_s, double depth_stamp_s, Clock::time_point arrival) {
    if (f.color.cols != camera_.width() || f.color.rows != camera_.height() || f.depth_m.size() != f.color.size()) {
      ROS_ERROR_THROTTLE(5, "seamesh: frame skipped: colour %dx%d, depth %dx%d, camera %dx%d", f.color.cols,
                         f.color.rows, f.depth_m.cols, f.depth_m.rows, camera_.width(), camera_.height());
      return;
    }
    f.stamp_s = rgb_stamp_s;
    f.depth_stamp_s = depth_stamp_s;
    f.color_path = rgb_topic_;
    f.depth_path = depth_topic_;
    {
      std::lock_guard<std::mutex> lock(arrival_mutex_);
      f.index = next_index_++;
      arrivals_[f.index] = arrival;
    }
    inbox_->push(std::move(f));
  }

  void publish_pose(const RgbdFrame& f, const cv::Mat& enhanced, const std::optional<Pose>& T, bool keyframe) {
    const ros::Time stamp(f.stamp_s);
    if (T) {
      nav_msgs::Odometry odom;
      odom.header.stamp = stamp;
      odom.header.frame_id = map_frame_;
      odom.child_frame_id = camera_frame_;
      odom.pose.pose = pose_msg(*T);
      odom_pub_.publish(odom);
      geometry_msgs::TransformStamped t;
      t.header = odom.header;
      t.child_frame_id = camera_frame_;
      t.transform.translation.x = odom.pose.pose.position.x;
      t.transform.translation.y = odom.pose.pose.position.y;
      t.transform.translation.z = odom.pose.pose.position.z;
      t.transform.rotation = odom.pose.pose.orientation;
      tf_.sendTransform(t);
    }
    const Clock::time_point published = Clock::now();
    {
      std::lock_guard<std::mutex> lock(arrival_mutex_);
      auto it = arrivals_.find(f.index);
      if (it != arrivals_.end()) {
        if (T) latency_ms_.push_back(std::chrono::duration<double, std::milli>(published - it->second).count());
        arrivals_.erase(arrivals_.begin(), std::next(it));  // older ones were dropped
      }
    }
    if (T && keyframe) {
      geometry_msgs::PoseStamped p;
      p.header.stamp = stamp;
      p.header.frame_id = map_frame_;
      p.pose = pose_msg(*T);
      path_.poses.push_back(p);
      path_.header.stamp = stamp;
      path_pub_.publish(path_);
    }
    if (enhanced_pub_.getNumSubscribers() > 0 && !enhanced.empty())
      enhanced_pub_.publish(ros_io::image_from_bgr(enhanced, "bgr8", camera_frame_, f.stamp_s));
  }

  // Rate-limited: building the mesh costs its size. Sends the blocks whose
  // faces changed since the last time, and deletes the emptied ones.
  void publish_mesh(const MeshMapper& mapper) {
    const Clock::time_point now = Clock::now();
    if (now - last_mesh_ < std::chrono::duration<double>(mesh_period_s_)) return;
    last_mesh_ = now;
    if (mesh_pub_.getNumSubscribers() == 0) return;
    const TexturedMesh mesh = mapper.build_mesh();
    const MeshBlockDiff::Update u = mesh_blocks_->update(mesh);
    const ros::Time stamp = ros::Time::now();
    visualization_msgs::MarkerArray msg;
    for (const MeshBlock& b : u.changed) msg.markers.push_back(mesh_marker(mesh, b, map_frame_, stamp));
    for (const int id : u.removed) {
      visualization_msgs::Marker m;
      m.header.frame_id = map_frame_;
      m.header.stamp = stamp;
      m.ns = kMeshNamespace;
      m.id = id;
      m.action = visualization_msgs::Marker::DELETE;
      msg.markers.push_back(m);
    }
    {
      std::lock_guard<std::mutex> lock(mesh_mutex_);
      for (const auto& m : msg.markers) {
        if (m.action == visualization_msgs::Marker::DELETE) mesh_markers_.erase(m.id);
        else mesh_markers_[m.id] = m;
      }
      ++mesh_stats_.updates;
      mesh_stats_.blocks += u.blocks;
      mesh_stats_.sent += u.changed.size();
    }
    if (!msg.markers.empty()) mesh_pub_.publish(msg);
  }

  // A new subscriber of ~mesh gets every block published so far.
  void on_mesh_subscriber(const ros::SingleSubscriberPublisher& sub) {
    visualization_msgs::MarkerArray all;
    {
      std::lock_guard<std::mutex> lock(mesh_mutex_);
      for (const auto& [id, m] : mesh_markers_) all.markers.push_back(m);
    }
    if (!all.markers.empty()) sub.publish(all);
  }

  bool save(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    std::lock_guard<std::mutex> lock(live_.save_mutex);
    if (!live_.save_now) {
      res.success = false;
      res.message = "no run in progress";
      return true;
    }
    try {
      live_.save_now();
      res.success = true;
      res.message = out_;
    } catch (const std::exception& e) {
      res.success = false;
      res.message = e.what();
    }
    return true;
  }

  void report_latency() {
    std::vector<double> lat;
    {
      std::lock_guard<std::mutex> lock(arrival_mutex_);
      lat = latency_ms_;
    }
    std::cout << fmt::format("  node             {} frames received, {} dropped in the inbox; image arrival to pose "
                             "published {:.1f} ms median over {} poses\n",
                             next_index_, inbox_->dropped(), lat.empty() ? 0.0 : median(lat), lat.size());
    {
      std::lock_guard<std::mutex> lock(mesh_mutex_);
      std::cout << fmt::format("  mesh marker      {} updates sent {} of their {} blocks\n", mesh_stats_.updates,
                               mesh_stats_.sent, mesh_stats_.blocks);
    }
    if (!latency_csv_.empty()) {
      std::ofstream out(latency_csv_);
      out << "latency_ms\n";
      for (double x : lat) out << x << "\n";
    }
  }

  ros::NodeHandle nh_, pnh_;
  Settings settings_;
  PipelineOptions options_;
  PinholeCamera camera_;
  std::atomic<bool> camera_known_{false};  // camera_ is set, frames are taken
  std::string out_, map_frame_, camera_frame_, latency_csv_;
  double mesh_period_s_ = 1.0, camera_info_timeout_s_ = 30.0;
  std::unique_ptr<FrameInbox> inbox_;
  LiveRun live_;
  ros::Publisher odom_pub_, path_pub_, mesh_pub_, enhanced_pub_;
  ros::ServiceServer save_srv_;
  tf2_ros::TransformBroadcaster tf_;
  message_filters::Subscriber<ImageMsg> rgb_sub_, depth_sub_;
  std::unique_ptr<message_filters::Synchronizer<SyncPolicy>> sync_;
  message_filters::Subscriber<CompressedMsg> rgb_compressed_sub_, depth_compressed_sub_;
  std::unique_ptr<message_filters::Synchronizer<CompressedSyncPolicy>> compressed_sync_;
  std::string rgb_topic_, depth_topic_;  // the subscribed topics, for messages
  nav_msgs::Path path_;  // tracking thread only
  Clock::time_point last_mesh_{};
  std::unique_ptr<MeshBlockDiff> mesh_blocks_;  // the mesh stage's thread only
  std::mutex mesh_mutex_;                       // guards the two below (a new subscriber reads them)
  std::map<int, visualization_msgs::Marker> mesh_markers_;
  struct {
    size_t updates = 0, blocks = 0, sent = 0;
  } mesh_stats_;
  std::mutex arrival_mutex_;
  int next_index_ = 0;
  std::map<int, Clock::time_point> arrivals_;
  std::vector<double> latency_ms_;
};

}  // namespace
}  // namespace seamesh

int main(int argc, char** argv) {
  ros::init(argc, argv, "seamesh");
  seamesh::keep_frame_buffers_in_heap();
  try {
    seamesh::Node node;
    // Callbacks (images, the save service) run on their own threads while
    // the pipeline runs on this one.
    ros::AsyncSpinner spinner(2);
    spinner.start();
    const int rc = node.run();
    spinner.stop();
    return rc;
  } catch (const seamesh::Error& e) {
    std::cerr << "seamesh_node: " << e.what() << "\n";
    return 1;
  }
}
