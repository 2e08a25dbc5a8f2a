#include "seamesh/rosbag/ros_image.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"

namespace seamesh::ros_io {
namespace {

// The message of IoError thrown by f, or "" when none is.
template <class F>
std::string io_error_of(F f) {
  try {
    f();
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}

TEST(RosImage, ColourEncodingsRoundTripToBgr) {
  const cv::Mat bgr = testing::random_texture(32, 24, 7, 1.0);
  for (const char* enc : {"rgb8", "bgr8"}) {
    const sensor_msgs::Image msg = image_from_bgr(bgr, enc, "cam", 1.5);
    EXPECT_EQ(msg.encoding, enc);
    EXPECT_EQ(msg.header.stamp.toSec(), 1.5);
    const cv::Mat back = color_from_image(msg, "/rgb");
    ASSERT_EQ(back.type(), CV_8UC3);
    EXPECT_EQ(cv::norm(back, bgr, cv::NORM_INF), 0) << enc;
  }
  // rgb8 really is stored red first.
  const sensor_msgs::Image rgb = image_from_bgr(bgr, "rgb8", "cam", 0);
  EXPECT_EQ(rgb.data[0], bgr.at<cv::Vec3b>(0, 0)[2]);
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  const cv::Mat mono = color_from_image(image_from_bgr(bgr, "mono8", "cam", 0), "/rgb");
  ASSERT_EQ(mono.type(), CV_8UC3);
  cv::Mat ch[3];
  cv::split(mono, ch);
  EXPECT_EQ(cv::norm(ch[1], grey, cv::NORM_INF), 0);
}

TEST(RosImage, UnsupportedColourEncodingNamesTopicAndEncoding) {
  sensor_msgs::Image msg = image_from_bgr(testing::random_texture(8, 8, 1, 0.5), "bgr8", "cam", 0);
  msg.encoding = "bayer_rggb8";
  const std::string e = io_error_of([&] { color_from_image(msg, "/camera/rgb/image_raw"); });
  EXPECT_NE(e.find("/camera/rgb/image_raw"), std::string::npos) << e;
  EXPECT_NE(e.find("bayer_rggb8"), std::string::npos) << e;
}

TEST(RosImage, TruncatedImageIsRefused) {
  sensor_msgs::Image msg = image_from_bgr(testing::random_texture(8, 8, 1, 0.5), "bgr8", "cam", 0);
  msg.data.resize(msg.data.size() / 2);
  EXPECT_NE(io_error_of([&] { color_from_image(msg, "/rgb"); }).find("/rgb"), std::string::npos);
}

TEST(RosImage, DepthEncodings) {
  cv::Mat m(2, 3, CV_32FC1);
  m.at<float>(0, 0) = 1.25f;
  m.at<float>(0, 1) = 0.f;
  m.at<float>(0, 2) = -1.f;
  m.at<float>(1, 0) = INFINITY;
  m.at<float>(1, 1) = NAN;
  m.at<float>(1, 2) = 3.5f;
  const cv::Mat d = depth_from_image(image_from_depth_m(m, "cam", 0), "/depth");
  ASSERT_EQ(d.type(), CV_32FC1);
  EXPECT_EQ(d.at<float>(0, 0), 1.25f);
  EXPECT_EQ(d.at<float>(1, 2), 3.5f);
  for (auto [r, c] : {std::pair{0, 1}, {0, 2}, {1, 0}, {1, 1}}) EXPECT_TRUE(std::isnan(d.at<float>(r, c))) << r << c;

  // 16UC1 is millimetres, 0 = no depth.
  sensor_msgs::Image mm = image_from_depth_m(m, "cam", 0);
  mm.encoding = "16UC1";
  mm.step = 3 * 2;
  const uint16_t raw[6] = {1500, 0, 20, 7, 0, 65535};
  mm.data.assign((const uint8_t*)raw, (const uint8_t*)raw + sizeof raw);
  const cv::Mat dm = depth_from_image(mm, "/depth");
  EXPECT_FLOAT_EQ(dm.at<float>(0, 0), 1.5f);
  EXPECT_TRUE(std::isnan(dm.at<float>(0, 1)));
  EXPECT_FLOAT_EQ(dm.at<float>(0, 2), 0.02f);
  EXPECT_FLOAT_EQ(dm.at<float>(1, 2), 65.535f);

  mm.encoding = "8UC1";
  const std::string e = io_error_of([&] { depth_from_image(mm, "/camera/depth/image"); });
  EXPECT_NE(e.find("/camera/depth/image"), std::string::npos) << e;
  EXPECT_NE(e.find("8UC1"), std::string::npos) << e;
}

sensor_msgs::CompressedImage compressed_depth(const cv::Mat& png16, const std::string& format, float a, float b) {
  sensor_msgs::CompressedImage msg;
  msg.format = format;
  msg.data.assign(12, 0);
  std::memcpy(msg.data.data() + 4, &a, 4);
  std::memcpy(msg.data.data() + 8, &b, 4);
  std::vector<uchar> buf;
  cv::imencode(".png", png16, buf);
  msg.data.insert(msg.data.end(), buf.begin(), buf.end());
  return msg;
}

TEST(RosImage, CompressedDepth) {
  cv::Mat mm(1, 3, CV_16UC1);
  mm.at<uint16_t>(0, 0) = 1000, mm.at<uint16_t>(0, 1) = 0, mm.at<uint16_t>(0, 2) = 2500;
  const cv::Mat d16 = depth_from_compressed(compressed_depth(mm, "16UC1; compressedDepth", 0, 0), "/d");
  EXPECT_FLOAT_EQ(d16.at<float>(0, 0), 1.0f);
  EXPECT_TRUE(std::isnan(d16.at<float>(0, 1)));
  EXPECT_FLOAT_EQ(d16.at<float>(0, 2), 2.5f);

  // 32FC1: quantised inverse depth, v = A / z + B.
  const float A = 1000.f, B = -10.f;
  cv::Mat q(1, 2, CV_16UC1);
  q.at<uint16_t>(0, 0) = (uint16_t)(A / 2.0f + B);  // 2 m
  q.at<uint16_t>(0, 1) = 0;
  const cv::Mat d32 = depth_from_compressed(compressed_depth(q, "32FC1; compressedDepth png", A, B), "/d");
  EXPECT_NEAR(d32.at<float>(0, 0), 2.0f, 1e-4);
  EXPECT_TRUE(std::isnan(d32.at<float>(0, 1)));

  sensor_msgs::CompressedImage bad;
  bad.format = "16UC1; compressedDepth";
  bad.data.assign(20, 7);
  EXPECT_NE(io_error_of([&] { depth_from_compressed(bad, "/camera/depth/compressedDepth"); })
                .find("/camera/depth/compressedDepth"),
            std::string::npos);
}

TEST(RosImage, CompressedColour) {
  const cv::Mat bgr = testing::random_texture(16, 16, 3, 1.0);
  sensor_msgs::CompressedImage msg;
  msg.format = "bgr8; png compressed bgr8";
  std::vector<uchar> buf;
  cv::imencode(".png", bgr, buf);
  msg.data.assign(buf.begin(), buf.end());
  EXPECT_EQ(cv::norm(color_from_compressed(msg, "/rgb"), bgr, cv::NORM_INF), 0);
  msg.data.resize(10);
  EXPECT_NE(io_error_of([&] { color_from_compressed(msg, "/rgb/compressed"); }).find("/rgb/compressed"),
            std::string::npos);
}

TEST(RosImage, CameraFromInfo) {
  sensor_msgs::CameraInfo info;
  info.width = 640, info.height = 480;
  info.K = {517.3, 0, 318.6, 0, 516.5, 255.3, 0, 0, 1};
  info.distortion_model = "plumb_bob";
  info.D = {0.2624, -0.9531, -0.0054, 0.0026, 1.1633};
  const PinholeCamera c = camera_from_info(info, "/camera/rgb/camera_info");
  EXPECT_EQ(c.width(), 640);
  EXPECT_EQ(c.fx(), 517.3);
  EXPECT_EQ(c.fy(), 516.5);
  EXPECT_EQ(c.cx(), 318.6);
  EXPECT_EQ(c.cy(), 255.3);
  EXPECT_EQ(c.distortion()[4], 1.1633);

  info.distortion_model = "equidistant";
  info.D = {0.1, 0.01, 0, 0};
  EXPECT_NE(io_error_of([&] { camera_from_info(info, "/cam/info"); }).find("equidistant"), std::string::npos);
  info.K = {};
  EXPECT_NE(io_error_of([&] { camera_from_info(info, "/cam/info"); }).find("/cam/info"), std::string::npos);
}

}  // namespace
}  // namespace seamesh::ros_io
