#include "seamesh/rosbag/bag_dataset.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"
#include "seamesh/rosbag/test_bag.h"

namespace fs = std::filesystem;

namespace seamesh {
namespace {

// A small in-memory sequence: textured colour, a depth ramp with holes, a
// depth stamp 4 ms after the colour stamp, and a moving ground truth.
class SyntheticDataset final : public Dataset {
 public:
  explicit SyntheticDataset(size_t n) : n_(n) {
    for (size_t i = 0; i < 3 * n_; ++i)
      gt_.push_back({kT0 + i / 90.0, make_pose({0.01 * i, 0, 0}, Eigen::Quaterniond::Identity())});
  }
  std::string format() const override { return "synthetic"; }
  std::string root() const override { return "synthetic"; }
  size_t size() const override { return n_; }
  double stamp_s(size_t i) const override { return kT0 + i / 30.0; }
  std::optional<Trajectory> ground_truth() const override { return gt_; }
  std::string color_relpath(size_t i) const override { return std::to_string(i); }
  RgbdFrame load(size_t i) const override {
    RgbdFrame f;
    f.index = (int)i;
    f.stamp_s = stamp_s(i);
    f.depth_stamp_s = f.stamp_s + 0.004;
    f.color = testing::random_texture(40, 30, 100 + i, 1.0);
    f.depth_m = cv::Mat(30, 40, CV_32FC1);
    for (int r = 0; r < 30; ++r)
      for (int c = 0; c < 40; ++c) f.depth_m.at<float>(r, c) = (c % 7 == 0) ? NAN : 0.5f + 0.01f * r + 0.001f * i;
    return f;
  }
  static constexpr double kT0 = 1305031102.175304;

 private:
  size_t n_;
  Trajectory gt_;
};

const PinholeCamera kCam(40, 30, 35.0, 36.0, 19.5, 14.5, {0.1, -0.2, 0.001, 0.002, 0.05});

std::string make_bag(const std::string& tag, const TestBagOptions& o = {}, size_t n = 6) {
  const std::string path = testing::make_temp_dir(tag) + "/test.bag";
  write_test_bag(SyntheticDataset(n), kCam, path, o);
  return path;
}

bool same(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  // NaN compares unequal: compare the bytes.
  for (int r = 0; r < a.rows; ++r)
    if (std::memcmp(a.ptr(r), b.ptr(r), a.cols * a.elemSize())) return false;
  return true;
}

std::string io_error_of(const std::string& path, const DatasetOptions& o) {
  try {
    open_dataset(path, o);
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}

TEST(BagDataset, ReadsBackTheFramesBitForBit) {
  register_bag_reader();
  const std::string path = make_bag("bag_exact");
  const auto ds = open_dataset(path);
  const SyntheticDataset src(6);
  ASSERT_EQ(ds->format(), "bag");
  ASSERT_EQ(ds->size(), 6u);
  for (size_t i = 0; i < ds->size(); ++i) {
    const RgbdFrame a = ds->load(i), b = src.load(i);
    EXPECT_NEAR(ds->stamp_s(i), b.stamp_s, 1e-6);
    EXPECT_NEAR(a.depth_stamp_s, b.depth_stamp_s, 1e-6);
    EXPECT_TRUE(same(a.color, b.color)) << i;
    EXPECT_TRUE(same(a.depth_m, b.depth_m)) << i;
    EXPECT_NE(a.color_path.find("/camera/rgb/image_color"), std::string::npos);
  }
  // The camera from CameraInfo, the ground truth from /tf (the frequent pair).
  ASSERT_TRUE(ds->default_camera());
  EXPECT_EQ(ds->default_camera()->fx(), 35.0);
  EXPECT_EQ(ds->default_camera()->cy(), 14.5);
  EXPECT_EQ(ds->default_camera()->distortion()[3], 0.002);
  ASSERT_TRUE(ds->ground_truth());
  ASSERT_EQ(ds->ground_truth()->size(), 18u);
  EXPECT_NEAR((*ds->ground_truth())[5].T_world_cam.translation().x(), 0.05, 1e-9);
}

TEST(BagDataset, OtherEncodings) {
  register_bag_reader();
  const SyntheticDataset src(3);
  for (const auto& [rgb, depth] : std::vector<std::pair<std::string, std::string>>{
           {"bgr8", "16UC1"}, {"png", "compressedDepth"}, {"mono8", "32FC1"}}) {
    TestBagOptions o;
    o.rgb_encoding = rgb;
    o.depth_encoding = depth;
    const auto ds = open_dataset(make_bag("bag_enc", o, 3));
    const RgbdFrame a = ds->load(1), b = src.load(1);
    if (rgb != "mono8") {
      EXPECT_TRUE(same(a.color, b.color)) << rgb;
    }
    // Millimetre encodings round depth to 1 mm.
    for (int r = 0; r < 30; ++r)
      for (int c = 0; c < 40; ++c) {
        const float x = a.depth_m.at<float>(r, c), y = b.depth_m.at<float>(r, c);
        if (std::isnan(y)) {
          EXPECT_TRUE(std::isnan(x));
        } else {
          EXPECT_NEAR(x, y, 0.0006) << depth;
        }
      }
  }
}

// The same frames with a right image (a shifted texture) beside each.
class StereoDataset final : public Dataset {
 public:
  explicit StereoDataset(size_t n) : rgbd_(n) {}
  std::string format() const override { return "synthetic-stereo"; }
  std::string root() const override { return "synthetic-stereo"; }
  size_t size() const override { return rgbd_.size(); }
  double stamp_s(size_t i) const override { return rgbd_.stamp_s(i); }
  std::optional<Trajectory> ground_truth() const override { return rgbd_.ground_truth(); }
  std::string color_relpath(size_t i) const override { return rgbd_.color_relpath(i); }
  bool has_right() const override { return true; }
  RgbdFrame load(size_t i) const override {
    RgbdFrame f = rgbd_.load(i);
    f.right = testing::random_texture(40, 30, 500 + i, 1.0);
    return f;
  }

 private:
  SyntheticDataset rgbd_;
};

// A stereo bag: the colour topic is the left image, the right topic is
// found by its name, and without a depth topic the frames carry none (the
// stereo stage makes it). With a depth topic, right is read only when named.
TEST(BagDataset, StereoPairsWithAndWithoutDepth) {
  register_bag_reader();
  const StereoDataset src(4);
  TestBagOptions o;
  o.depth_encoding = "none";
  const std::string path = testing::make_temp_dir("bag_stereo") + "/stereo.bag";
  write_test_bag(src, kCam, path, o);
  const auto ds = open_dataset(path);
  ASSERT_EQ(ds->size(), 4u);
  EXPECT_TRUE(ds->has_right());
  EXPECT_FALSE(ds->has_depth());
  for (size_t i = 0; i < ds->size(); ++i) {
    const RgbdFrame a = ds->load(i), b = src.load(i);
    EXPECT_TRUE(same(a.color, b.color)) << i;
    EXPECT_TRUE(same(a.right, b.right)) << i;
    EXPECT_NE(a.right_path.find("/camera/right/image_color"), std::string::npos) << a.right_path;
    ASSERT_EQ(a.depth_m.size(), a.color.size());
    EXPECT_EQ(cv::countNonZero(a.depth_m == a.depth_m), 0);  // all NaN: no depth
  }
  EXPECT_NE(format_bag_info(describe_bag(path)).find("right /camera/right/image_color"), std::string::npos)
      << format_bag_info(describe_bag(path));
  // With depth, the right topic is read only when named.
  o.depth_encoding = "32FC1";
  const std::string both = testing::make_temp_dir("bag_stereo_depth") + "/both.bag";
  write_test_bag(src, kCam, both, o);
  EXPECT_FALSE(open_dataset(both)->has_right());
  DatasetOptions named;
  named.right_topic = "/camera/right/image_color";
  const auto ds2 = open_dataset(both, named);
  EXPECT_TRUE(ds2->has_right());
  EXPECT_TRUE(ds2->has_depth());
  EXPECT_TRUE(same(ds2->load(2).right, src.load(2).right));
  EXPECT_TRUE(same(ds2->load(2).depth_m, src.load(2).depth_m));
  // A named right topic that the bag lacks is refused, naming it.
  named.right_topic = "/nope";
  EXPECT_NE(io_error_of(both, named).find("/nope"), std::string::npos);
}

TEST(BagDataset, NoCameraInfoNoGroundTruth) {
  register_bag_reader();
  TestBagOptions o;
  o.camera_info = false;
  o.tf = false;
  const auto ds = open_dataset(make_bag("bag_bare", o));
  EXPECT_FALSE(ds->default_camera());
  EXPECT_FALSE(ds->ground_truth());
}

TEST(BagDataset, GroundTruthFromAChosenTfFrame) {
  register_bag_reader();
  DatasetOptions o;
  o.gt_frame = "openni_rgb_frame";
  const auto ds = open_dataset(make_bag("bag_tf"), o);
  ASSERT_TRUE(ds->ground_truth());
  EXPECT_EQ(ds->ground_truth()->size(), 2u);  // the mount, every third frame
  o.gt_frame = "nope";
  const std::string e = io_error_of(make_bag("bag_tf2"), o);
  EXPECT_NE(e.find("'nope'"), std::string::npos) << e;
  EXPECT_NE(e.find("world -> openni_rgb_optical_frame"), std::string::npos) << e;
}

TEST(BagDataset, ErrorsNameTheTopicOrTheFile) {
  register_bag_reader();
  const std::string bag = make_bag("bag_err");
  DatasetOptions o;
  o.rgb_topic = "/camera/rgb/image_raw";
  std::string e = io_error_of(bag, o);
  EXPECT_NE(e.find("/camera/rgb/image_raw"), std::string::npos) << e;
  EXPECT_NE(e.find("/camera/rgb/image_color"), std::string::npos) << e;  // lists what there is
  o.rgb_topic = "/camera/rgb/camera_info";
  e = io_error_of(bag, o);
  EXPECT_NE(e.find("sensor_msgs/CameraInfo"), std::string::npos) << e;
  o = {};
  o.depth_topic = "/camera/rgb/image_color";
  e = io_error_of(bag, o);
  EXPECT_NE(e.find("same topic"), std::string::npos) << e;

  const std::string dir = testing::make_temp_dir("bag_bad");
  const std::string junk = dir + "/junk.bag";
  std::ofstream(junk) << "not a bag\n";
  e = io_error_of(junk, {});
  EXPECT_NE(e.find(junk), std::string::npos) << e;
  e = io_error_of(dir + "/missing.bag", {});
  EXPECT_NE(e.find("missing.bag"), std::string::npos) << e;
  DatasetOptions forced;
  forced.format = "bag";
  e = io_error_of(dir, forced);
  EXPECT_NE(e.find("not a bag file"), std::string::npos) << e;
}

TEST(BagDataset, WrongEncodingIsFoundAtTheFirstFrame) {
  register_bag_reader();
  // A depth topic given as the colour one: opening loads frame 0, which fails naming the topic.
  DatasetOptions o;
  o.rgb_topic = "/camera/depth/image";
  o.depth_topic = "/camera/depth/image";
  EXPECT_NE(io_error_of(make_bag("bag_enc_err"), o).find("same topic"), std::string::npos);
  TestBagOptions t;
  t.depth_encoding = "16UC1";
  const std::string bag = make_bag("bag_enc_err2", t);
  o = {};
  o.rgb_topic = "/camera/depth/image";
  o.depth_topic = "/camera/rgb/image_color";
  const std::string e = io_error_of(bag, o);
  EXPECT_NE(e.find("'/camera/depth/image'"), std::string::npos) << e;
  EXPECT_NE(e.find("16UC1"), std::string::npos) << e;
}

TEST(BagDataset, InfoListsTopicsAndTheChoice) {
  const std::string bag = make_bag("bag_info");
  const BagInfo info = describe_bag(bag);
  ASSERT_EQ(info.topics.size(), 4u);
  EXPECT_EQ(info.chosen.rgb, "/camera/rgb/image_color");
  EXPECT_EQ(info.chosen.depth, "/camera/depth/image");
  EXPECT_EQ(info.chosen.camera_info, "/camera/rgb/camera_info");
  EXPECT_EQ(info.chosen.gt, "/tf");
  EXPECT_EQ(info.tf_pair, "world -> openni_rgb_optical_frame");
  for (const auto& t : info.topics)
    if (t.name == "/camera/rgb/image_color") {
      EXPECT_EQ(t.count, 6u);
      EXPECT_NEAR(t.rate_hz(), 30.0, 0.01);
    }
  const std::string text = format_bag_info(info);
  EXPECT_NE(text.find("sensor_msgs/Image"), std::string::npos) << text;
  EXPECT_NE(text.find("would use colour /camera/rgb/image_color"), std::string::npos) << text;
}

TEST(BagDataset, TopicGuesses) {
  const std::vector<BagTopic> topics = {
      {"/cam/color/image_raw/compressed", "sensor_msgs/CompressedImage", 10},
      {"/cam/color/image_raw", "sensor_msgs/Image", 10},
      {"/cam/aligned_depth_to_color/image_raw", "sensor_msgs/Image", 10},
      {"/cam/depth/camera_info", "sensor_msgs/CameraInfo", 10},
      {"/cam/color/camera_info", "sensor_msgs/CameraInfo", 10},
      {"/odom", "nav_msgs/Odometry", 50},
      {"/tf", "tf2_msgs/TFMessage", 50},
  };
  const BagTopicChoice c = choose_bag_topics("x.bag", topics, {});
  EXPECT_EQ(c.rgb, "/cam/color/image_raw");
  EXPECT_EQ(c.depth, "/cam/aligned_depth_to_color/image_raw");
  EXPECT_EQ(c.camera_info, "/cam/color/camera_info");
  EXPECT_EQ(c.gt, "/odom");
  try {
    choose_bag_topics("x.bag", {topics[3]}, {});
    FAIL() << "no image topic, yet a choice";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("--rgb-topic"), std::string::npos) << e.what();
  }
}

TEST(BagDataset, RealTumFramesMatchTheFolder) {
  const std::string tum = testing::shared_data_dir() + "/tum_fr1_rpy_150";
  SEAMESH_REQUIRE_DATA(tum);
  register_bag_reader();
  const Settings s = Settings::load(std::string(SEAMESH_SOURCE_DIR) + "/settings/tum_fr1.yaml");
  const auto folder = open_dataset(tum, read_dataset_options(s));
  TestBagOptions o;
  o.frames = 5;
  const std::string bag = testing::make_temp_dir("bag_tum") + "/tum.bag";
  write_test_bag(*folder, read_camera(s), bag, o);
  const auto ds = open_dataset(bag, read_dataset_options(s));
  ASSERT_EQ(ds->size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    const RgbdFrame a = ds->load(i), b = folder->load(i);
    EXPECT_NEAR(ds->stamp_s(i), folder->stamp_s(i), 1e-6);
    EXPECT_TRUE(same(a.color, b.color));
    EXPECT_TRUE(same(a.depth_m, b.depth_m));
  }
  EXPECT_EQ(ds->default_camera()->fx(), read_camera(s).fx());
}

}  // namespace
}  // namespace seamesh
