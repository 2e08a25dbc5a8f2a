#include "seamesh/rosbag/bag_dataset.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <geometry_msgs/PoseStamped.h>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <tf2_msgs/TFMessage.h>

#include "seamesh/core/error.h"
#include "seamesh/io/association.h"
#include "seamesh/rosbag/ros_image.h"

namespace fs = std::filesystem;

namespace seamesh {
namespace {

constexpr const char* kImage = "sensor_msgs/Image";
constexpr const char* kCompressed = "sensor_msgs/CompressedImage";
constexpr const char* kCameraInfo = "sensor_msgs/CameraInfo";
constexpr const char* kPose = "geometry_msgs/PoseStamped";
constexpr const char* kOdometry = "nav_msgs/Odometry";

bool is_image(const std::string& type) { return type == kImage || type == kCompressed; }
bool is_tf(const BagTopic& t) { return t.type == "tf2_msgs/TFMessage" || t.type == "tf/tfMessage"; }
bool is_pose(const BagTopic& t) { return t.type == kPose || t.type == kOdometry; }
bool contains(const std::string& s, const char* what) { return s.find(what) != std::string::npos; }

std::unique_ptr<rosbag::Bag> open_bag(const std::string& path) {
  if (!fs::is_regular_file(path)) throw IoError(fmt::format("bag '{}' does not exist or is not a file", path));
  auto bag = std::make_unique<rosbag::Bag>();
  try {
    bag->open(path, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    throw IoError(fmt::format("bag '{}' cannot be read as a ROS 1 bag: {}", path, e.what()));
  }
  return bag;
}

std::vector<BagTopic> list_topics(const rosbag::Bag& bag) {
  std::map<std::string, BagTopic> by_name;
  rosbag::View all(bag);
  for (const rosbag::ConnectionInfo* c : all.getConnections()) {
    BagTopic& t = by_name[c->topic];
    t.name = c->topic;
    t.type = c->datatype;
  }
  for (auto& [name, t] : by_name) {
    rosbag::View v(bag, rosbag::TopicQuery(name));
    t.count = v.size();
    if (t.count) {
      t.first_s = v.getBeginTime().toSec();
      t.last_s = v.getEndTime().toSec();
    }
  }
  std::vector<BagTopic> out;
  for (auto& kv : by_name) out.push_back(kv.second);
  return out;
}

std::string list_of(const std::vector<BagTopic>& topics, bool images_only) {
  std::string s;
  for (const auto& t : topics)
    if (!images_only || is_image(t.type)) s += fmt::format("{}{} ({})", s.empty() ? "" : ", ", t.name, t.type);
  return s.empty() ? "none" : s;
}

const BagTopic* find_topic(const std::vector<BagTopic>& topics, const std::string& name) {
  for (const auto& t : topics)
    if (t.name == name) return &t;
  return nullptr;
}

// A topic given by the user: it must exist, hold messages and be of one of `types`.
void check_given(const std::string& path, const std::vector<BagTopic>& topics, const std::string& name,
                 const char* key, const std::vector<std::string>& types) {
  const BagTopic* t = find_topic(topics, name);
  if (!t)
    throw IoError(fmt::format("bag '{}' has no topic '{}' ({}); its topics: {}", path, name, key, list_of(topics, false)));
  if (std::find(types.begin(), types.end(), t->type) == types.end()) {
    std::string want;
    for (const auto& x : types) want += (want.empty() ? "" : " or ") + x;
    throw IoError(fmt::format("bag '{}': topic '{}' ({}) is {}, expected {}", path, name, key, t->type, want));
  }
  if (t->count == 0) throw IoError(fmt::format("bag '{}': topic '{}' ({}) holds no messages", path, name, key));
}

// The best-named image topic: contains one of `names`, none of `not_names`;
// raw sensor_msgs/Image before CompressedImage, then the shortest name.
std::string guess_image(const std::vector<BagTopic>& topics, const std::vector<const char*>& names,
                        const std::vector<const char*>& not_names) {
  const BagTopic* best = nullptr;
  auto rank = [](const BagTopic& t) { return std::make_pair(t.type == kImage ? 0 : 1, t.name.size()); };
  for (const auto& t : topics) {
    if (!is_image(t.type) || t.count == 0) continue;
    bool named = false, excluded = false;
    for (const char* n : names) named |= contains(t.name, n);
    for (const char* n : not_names) excluded |= contains(t.name, n);
    if (named && !excluded && (!best || rank(t) < rank(*best))) best = &t;
  }
  return best ? best->name : "";
}

std::string parent_ns(const std::string& topic) {
  const auto slash = topic.rfind('/');
  return slash == std::string::npos ? "" : topic.substr(0, slash);
}

// Stamp of a header, or the bag time when the header has none.
double stamp_or(const ros::Time& header, const rosbag::MessageInstance& m) {
  return header.isZero() ? m.getTime().toSec() : header.toSec();
}

Pose pose_from_msg(const geometry_msgs::Point& p, const geometry_msgs::Quaternion& q) {
  return make_pose({p.x, p.y, p.z}, Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized());
}

// The (parent, child) pair of /tf to read as ground truth: the one whose
// child is `child` when given, else the most frequent pair.
std::pair<std::string, std::string> choose_tf_pair(const std::string& path, const rosbag::Bag& bag,
                                                   const std::string& topic, const std::string& child) {
  std::map<std::pair<std::string, std::string>, size_t> counts;
  rosbag::View v(bag, rosbag::TopicQuery(topic));
  for (const rosbag::MessageInstance& m : v)
    if (auto tf = m.instantiate<tf2_msgs::TFMessage>())
      for (const auto& t : tf->transforms) ++counts[{t.header.frame_id, t.child_frame_id}];
  std::pair<std::string, std::string> best;
  size_t best_n = 0;
  std::string all;
  for (const auto& [pair, n] : counts) {
    all += fmt::format("{}{} -> {} ({})", all.empty() ? "" : ", ", pair.first, pair.second, n);
    if ((child.empty() || pair.second == child) && n > best_n) best = pair, best_n = n;
  }
  if (!best_n)
    throw IoError(fmt::format("bag '{}': topic '{}' has no transform {}(Dataset.gt_frame); its transforms: {}", path,
                              topic, child.empty() ? "" : fmt::format("to child frame '{}' ", child),
                              all.empty() ? "none" : all));
  return best;
}

Trajectory read_ground_truth(const std::string& path, const rosbag::Bag& bag, const std::vector<BagTopic>& topics,
                             const std::string& topic, const std::string& child) {
  Trajectory gt;
  const BagTopic* t = find_topic(topics, topic);
  if (!t) return gt;
  if (is_tf(*t)) {
    const auto [parent, kid] = choose_tf_pair(path, bag, topic, child);
    for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(topic)))
      if (auto tf = m.instantiate<tf2_msgs::TFMessage>())
        for (const auto& x : tf->transforms)
          if (x.header.frame_id == parent && x.child_frame_id == kid) {
            geometry_msgs::Point p;
            p.x = x.transform.translation.x, p.y = x.transform.translation.y, p.z = x.transform.translation.z;
            gt.push_back({stamp_or(x.header.stamp, m), pose_from_msg(p, x.transform.rotation)});
          }
    spdlog::info("bag '{}': ground truth from {} ({} -> {}, {} poses)", path, topic, parent, kid, gt.size());
  } else {
    for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(topic))) {
      if (auto p = m.instantiate<geometry_msgs::PoseStamped>())
        gt.push_back({stamp_or(p->header.stamp, m), pose_from_msg(p->pose.position, p->pose.orientation)});
      else if (auto o = m.instantiate<nav_msgs::Odometry>())
        gt.push_back({stamp_or(o->header.stamp, m), pose_from_msg(o->pose.pose.position, o->pose.pose.orientation)});
    }
  }
  std::stable_sort(gt.begin(), gt.end(), [](const StampedPose& a, const StampedPose& b) { return a.stamp_s < b.stamp_s; });
  return gt;
}

// One image message of the bag, with its header stamp.
struct ImageRef {
  double stamp_s;
  rosbag::MessageInstance msg;
};

std::vector<ImageRef> index_images(const rosbag::Bag& bag, const std::string& topic) {
  std::vector<ImageRef> refs;
  for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(topic))) {
    ros::Time stamp;
    if (auto im = m.instantiate<sensor_msgs::Image>()) stamp = im->header.stamp;
    else if (auto c = m.instantiate<sensor_msgs::CompressedImage>()) stamp = c->header.stamp;
    else continue;
    refs.push_back({stamp_or(stamp, m), m});
  }
  return refs;
}

class BagDataset final : public Dataset {
 public:
  BagDataset(const std::string& path, const DatasetOptions& o) : path_(path), bag_(open_bag(path)) {
    const std::vector<BagTopic> topics = list_topics(*bag_);
    topics_ = choose_bag_topics(path, topics, o);
    rgb_compressed_ = find_topic(topics, topics_.rgb)->type == kCompressed;
    const std::vector<ImageRef> rgb = index_images(*bag_, topics_.rgb);
    std::vector<double> ta;
    for (const auto& r : rgb) ta.push_back(r.stamp_s);
    // Colour frames paired with each other topic; a frame needs all of them.
    std::vector<std::optional<ImageRef>> depth_of(rgb.size()), right_of(rgb.size());
    auto pair_with = [&](const std::string& topic, std::vector<std::optional<ImageRef>>* of) {
      const std::vector<ImageRef> other = index_images(*bag_, topic);
      std::vector<double> tb;
      for (const auto& d : other) tb.push_back(d.stamp_s);
      for (const auto& [i, j] : associate_one_to_one(ta, tb, o.max_dt_s)) (*of)[i].emplace(other[j]);
      return other.size();
    };
    const size_t n_depth = topics_.depth.empty() ? 0 : pair_with(topics_.depth, &depth_of);
    const size_t n_right = topics_.right.empty() ? 0 : pair_with(topics_.right, &right_of);
    if (!topics_.depth.empty()) depth_compressed_ = find_topic(topics, topics_.depth)->type == kCompressed;
    if (!topics_.right.empty()) right_compressed_ = find_topic(topics, topics_.right)->type == kCompressed;
    for (size_t i = 0; i < rgb.size(); ++i)
      if ((topics_.depth.empty() || depth_of[i]) && (topics_.right.empty() || right_of[i]))
        frames_.push_back({rgb[i], depth_of[i], right_of[i]});
    const std::string others = (topics_.depth.empty() ? "" : fmt::format("depth on '{}' ({} messages)", topics_.depth, n_depth)) +
                               (topics_.depth.empty() || topics_.right.empty() ? "" : " and ") +
                               (topics_.right.empty() ? "" : fmt::format("right on '{}' ({} messages)", topics_.right, n_right));
    if (frames_.empty())
      throw IoError(fmt::format("bag '{}': no colour message on '{}' ({}) has {} within Dataset.max_dt_s = {} s", path,
                                topics_.rgb, rgb.size(), others, o.max_dt_s));
    spdlog::info("bag '{}': {} frames from {} ({} messages) with {}", path, frames_.size(), topics_.rgb, rgb.size(),
                 others);
    if (!topics_.camera_info.empty()) read_camera_info();
    if (!topics_.gt.empty()) {
      Trajectory gt = read_ground_truth(path, *bag_, topics, topics_.gt, o.gt_frame);
      if (!gt.empty()) gt_ = std::move(gt);
    }
  }

  std::string format() const override { return "bag"; }
  std::string root() const override { return path_; }
  size_t size() const override { return frames_.size(); }
  double stamp_s(size_t i) const override { return entry(i).rgb.stamp_s; }
  std::optional<Trajectory> ground_truth() const override { return gt_; }
  std::optional<PinholeCamera> default_camera() const override { return camera_; }
  std::string color_relpath(size_t i) const override { return fmt::format("rgb/{:.6f}.png", stamp_s(i)); }
  bool has_right() const override { return !topics_.right.empty(); }
  bool has_depth() const override { return !topics_.depth.empty(); }

  RgbdFrame load(size_t i) const override {
    const Entry& e = entry(i);
    RgbdFrame f;
    f.index = (int)i;
    f.stamp_s = e.rgb.stamp_s;
    f.depth_stamp_s = e.depth ? e.depth->stamp_s : e.rgb.stamp_s;
    f.color_path = fmt::format("{}:{}@{:.6f}", path_, topics_.rgb, e.rgb.stamp_s);
    if (e.depth) f.depth_path = fmt::format("{}:{}@{:.6f}", path_, topics_.depth, e.depth->stamp_s);
    if (e.right) f.right_path = fmt::format("{}:{}@{:.6f}", path_, topics_.right, e.right->stamp_s);
    try {
      // rosbag::Bag reads through one file handle.
      std::lock_guard<std::mutex> lock(mutex_);
      f.color = rgb_compressed_ ? ros_io::color_from_compressed(*instantiate<sensor_msgs::CompressedImage>(e.rgb),
                                                                topics_.rgb)
                                : ros_io::color_from_image(*instantiate<sensor_msgs::Image>(e.rgb), topics_.rgb);
      if (e.depth)
        f.depth_m = depth_compressed_ ? ros_io::depth_from_compressed(
                                            *instantiate<sensor_msgs::CompressedImage>(*e.depth), topics_.depth)
                                      : ros_io::depth_from_image(*instantiate<sensor_msgs::Image>(*e.depth), topics_.depth);
      else f.depth_m = cv::Mat(f.color.size(), CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
      if (e.right)
        f.right = right_compressed_
                      ? ros_io::color_from_compressed(*instantiate<sensor_msgs::CompressedImage>(*e.right), topics_.right)
                      : ros_io::color_from_image(*instantiate<sensor_msgs::Image>(*e.right), topics_.right);
    } catch (const IoError& ex) {
      throw IoError(fmt::format("frame {}: bag '{}': {}", i, path_, ex.what()));
    }
    if (!f.right.empty() && f.right.size() != f.color.size())
      throw IoError(fmt::format("frame {}: bag '{}': left on '{}' is {}x{} but right on '{}' is {}x{}", i, path_,
                                topics_.rgb, f.color.cols, f.color.rows, topics_.right, f.right.cols, f.right.rows));
    if (f.color.size() != f.depth_m.size())
      throw IoError(fmt::format("frame {}: bag '{}': colour on '{}' is {}x{} but depth on '{}' is {}x{}", i, path_,
                                topics_.rgb, f.color.cols, f.color.rows, topics_.depth, f.depth_m.cols,
                                f.depth_m.rows));
    return f;
  }

 private:
  struct Entry {
    ImageRef rgb;
    std::optional<ImageRef> depth, right;  // each present when its topic is read
  };

  template <class M>
  boost::shared_ptr<M> instantiate(const ImageRef& r) const {
    try {
      auto m = r.msg.template instantiate<M>();
      if (m) return m;
    } catch (const rosbag::BagException& ex) {
      throw IoError(fmt::format("topic '{}': cannot read the message at {:.6f}: {}", r.msg.getTopic(), r.stamp_s,
                                ex.what()));
    }
    throw IoError(fmt::format("topic '{}': message at {:.6f} is not a {}", r.msg.getTopic(), r.stamp_s,
                              r.msg.getDataType()));
  }

  void read_camera_info() {
    for (const rosbag::MessageInstance& m : rosbag::View(*bag_, rosbag::TopicQuery(topics_.camera_info)))
      if (auto info = m.instantiate<sensor_msgs::CameraInfo>()) {
        try {
          camera_ = ros_io::camera_from_info(*info, topics_.camera_info);
        } catch (const Error& e) {
          throw IoError(fmt::format("bag '{}': {}", path_, e.what()));
        }
        return;
      }
  }

  const Entry& entry(size_t i) const {
    if (i >= frames_.size())
      throw Error(fmt::format("bag '{}': frame {} out of range (size {})", path_, i, frames_.size()));
    return frames_[i];
  }

  std::string path_;
  std::unique_ptr<rosbag::Bag> bag_;
  BagTopicChoice topics_;
  bool rgb_compressed_ = false, depth_compressed_ = false, right_compressed_ = false;
  std::vector<Entry> frames_;
  std::optional<Trajectory> gt_;
  std::optional<PinholeCamera> camera_;
  mutable std::mutex mutex_;
};

}  // namespace

BagTopicChoice choose_bag_topics(const std::string& path, const std::vector<BagTopic>& topics,
                                 const DatasetOptions& o) {
  BagTopicChoice c;
  const std::vector<std::string> images{kImage, kCompressed};
  if (!o.rgb_topic.empty()) check_given(path, topics, c.rgb = o.rgb_topic, "Dataset.rgb_topic, --rgb-topic", images);
  else c.rgb = guess_image(topics, {"rgb", "color", "colour", "image_color", "left"}, {"depth", "right"});
  if (c.rgb.empty())
    throw IoError(fmt::format("bag '{}': no colour topic found (an image topic named rgb or color); pass --rgb-topic. "
                              "Image topics: {}",
                              path, list_of(topics, true)));
  if (!o.depth_topic.empty())
    check_given(path, topics, c.depth = o.depth_topic, "Dataset.depth_topic, --depth-topic", images);
  else c.depth = guess_image(topics, {"depth"}, {});
  // A right image is guessed only for a bag without depth: an RGB-D bag
  // keeps its frames as they are.
  if (!o.right_topic.empty())
    check_given(path, topics, c.right = o.right_topic, "Dataset.right_topic, --right-topic", images);
  else if (c.depth.empty()) c.right = guess_image(topics, {"right"}, {"depth"});
  if (!c.right.empty() && c.right == c.rgb)
    throw IoError(fmt::format("bag '{}': left and right are the same topic '{}'", path, c.rgb));
  if (c.depth.empty() && c.right.empty())
    throw IoError(fmt::format("bag '{}': no depth topic found (an image topic named depth) and no right image "
                              "(one named right); pass --depth-topic or --right-topic. Image topics: {}",
                              path, list_of(topics, true)));
  if (c.depth == c.rgb) throw IoError(fmt::format("bag '{}': colour and depth are the same topic '{}'", path, c.rgb));
  if (!o.camera_info_topic.empty()) {
    check_given(path, topics, c.camera_info = o.camera_info_topic, "Dataset.camera_info_topic, --camera-info-topic",
                {kCameraInfo});
  } else {
    // The CameraInfo beside the colour topic, else any named like colour.
    const std::string beside = parent_ns(c.rgb) + "/camera_info";
    for (const auto& t : topics)
      if (t.type == kCameraInfo && t.count && t.name == beside) c.camera_info = t.name;
    for (const auto& t : topics)
      if (c.camera_info.empty() && t.type == kCameraInfo && t.count && !contains(t.name, "depth")) c.camera_info = t.name;
  }
  if (!o.gt_topic.empty()) {
    check_given(path, topics, c.gt = o.gt_topic, "Dataset.gt_topic, --gt-topic",
                {kPose, kOdometry, "tf2_msgs/TFMessage", "tf/tfMessage"});
  } else {
    for (const auto& t : topics)
      if (c.gt.empty() && is_pose(t) && t.count) c.gt = t.name;
    for (const auto& t : topics)
      if (c.gt.empty() && is_tf(t) && t.count && t.name == "/tf") c.gt = t.name;
  }
  return c;
}

BagInfo describe_bag(const std::string& path, const DatasetOptions& o) {
  const auto bag = open_bag(path);
  BagInfo info;
  info.path = path;
  info.topics = list_topics(*bag);
  rosbag::View all(*bag);
  info.messages = all.size();
  if (info.messages) {
    info.start_s = all.getBeginTime().toSec();
    info.duration_s = all.getEndTime().toSec() - info.start_s;
  }
  try {
    info.chosen = choose_bag_topics(path, info.topics, o);
    const BagTopic* gt = find_topic(info.topics, info.chosen.gt);
    if (gt && is_tf(*gt)) {
      const auto [parent, child] = choose_tf_pair(path, *bag, gt->name, o.gt_frame);
      info.tf_pair = parent + " -> " + child;
    }
  } catch (const IoError& e) {
    info.choice_error = e.what();
  }
  return info;
}

std::string format_bag_info(const BagInfo& info) {
  std::string s = fmt::format("bag       {}\nduration  {:.2f} s from {:.6f}, {} messages\n", info.path,
                              info.duration_s, info.start_s, info.messages);
  size_t w = 5;
  for (const auto& t : info.topics) w = std::max(w, t.name.size());
  s += fmt::format("{:<{}}  {:<30}  {:>7}  {:>9}  {}\n", "topic", w, "type", "count", "rate", "used as");
  const BagTopicChoice& c = info.chosen;
  for (const auto& t : info.topics) {
    std::string use = t.name == c.rgb           ? (c.right.empty() ? "colour" : "colour (left)")
                      : t.name == c.depth       ? "depth"
                      : t.name == c.right       ? "right"
                      : t.name == c.camera_info ? "camera"
                      : t.name == c.gt          ? "ground truth"
                                                : "";
    if (use == "ground truth" && !info.tf_pair.empty()) use += " (" + info.tf_pair + ")";
    s += fmt::format("{:<{}}  {:<30}  {:>7}  {:>6.2f} Hz  {}\n", t.name, w, t.type, t.count, t.rate_hz(), use);
  }
  if (!info.choice_error.empty()) s += "cannot run on it as it is: " + info.choice_error + "\n";
  else
    s += fmt::format("would use colour {}, depth {}{}, camera {}, ground truth {}\n", c.rgb,
                     c.depth.empty() ? "from the stereo pair" : c.depth,
                     c.right.empty() ? "" : ", right " + c.right,
                     c.camera_info.empty() ? "from the settings (no CameraInfo)" : c.camera_info,
                     c.gt.empty() ? "none" : c.gt);
  return s;
}

std::unique_ptr<Dataset> open_bag_dataset(const std::string& path, const DatasetOptions& o) {
  return std::make_unique<BagDataset>(path, o);
}

void register_bag_reader() { register_file_dataset_reader({"bag", ".bag", open_bag_dataset}); }

}  // namespace seamesh
