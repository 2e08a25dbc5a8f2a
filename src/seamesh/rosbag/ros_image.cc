#include "seamesh/rosbag/ros_image.h"

#include <cv_bridge/cv_bridge.h>
#include <fmt/format.h>
#include <sensor_msgs/image_encodings.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"

namespace enc = sensor_msgs::image_encodings;

namespace seamesh::ros_io {
namespace {

// A message whose data is shorter than its header says would be read out of bounds.
void check_layout(const sensor_msgs::Image& msg, const std::string& topic) {
  if (msg.width == 0 || msg.height == 0)
    throw IoError(fmt::format("topic '{}': empty image ({}x{})", topic, msg.width, msg.height));
  if ((size_t)msg.step * msg.height > msg.data.size())
    throw IoError(fmt::format("topic '{}': image data holds {} bytes, less than step {} x height {}", topic,
                              msg.data.size(), msg.step, msg.height));
}

// The image in `want` encoding ("" = as it is). Without a conversion the
// result shares msg.data (no copy): the caller converts it into its own image.
cv::Mat to_cv(const sensor_msgs::Image& msg, const std::string& topic, const std::string& want) {
  try {
    return cv_bridge::toCvShare(msg, boost::shared_ptr<void const>(), want)->image;
  } catch (const cv_bridge::Exception& e) {
    throw IoError(fmt::format("topic '{}': cannot convert encoding '{}': {}", topic, msg.encoding, e.what()));
  }
}

// Metres from float depth: 0, negative and non-finite values mean no depth.
cv::Mat metres_from_float(const cv::Mat& f) {
  cv::Mat out(f.size(), CV_32FC1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int r = 0; r < f.rows; ++r) {
    const float* s = f.ptr<float>(r);
    float* d = out.ptr<float>(r);
    for (int c = 0; c < f.cols; ++c) d[c] = (std::isfinite(s[c]) && s[c] > 0.f) ? s[c] : nan;
  }
  return out;
}

cv::Mat metres_from_mm(const cv::Mat& mm) {
  cv::Mat out(mm.size(), CV_32FC1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int r = 0; r < mm.rows; ++r) {
    const uint16_t* s = mm.ptr<uint16_t>(r);
    float* d = out.ptr<float>(r);
    for (int c = 0; c < mm.cols; ++c) d[c] = s[c] > 0 ? s[c] * 0.001f : nan;
  }
  return out;
}

cv::Mat decode(const std::vector<uint8_t>& data, size_t offset, int flags, const std::string& topic,
               const std::string& format) {
  if (data.size() <= offset) throw IoError(fmt::format("topic '{}': compressed image ('{}') is empty", topic, format));
  const cv::Mat buf(1, (int)(data.size() - offset), CV_8UC1, const_cast<uint8_t*>(data.data() + offset));
  cv::Mat m = cv::imdecode(buf, flags);
  if (m.empty()) throw IoError(fmt::format("topic '{}': cannot decode the compressed image ('{}')", topic, format));
  return m;
}

}  // namespace

cv::Mat color_from_image(const sensor_msgs::Image& msg, const std::string& topic) {
  check_layout(msg, topic);
  const std::string& e = msg.encoding;
  if (e != enc::RGB8 && e != enc::BGR8 && e != enc::RGBA8 && e != enc::BGRA8 && e != enc::MONO8)
    throw IoError(fmt::format("topic '{}': colour encoding '{}' is not supported (rgb8, bgr8, rgba8, bgra8, mono8)",
                              topic, e));
  cv::Mat bgr = to_cv(msg, topic, enc::BGR8);
  return e == enc::BGR8 ? bgr.clone() : bgr;  // bgr8 shares msg.data: a copy that outlives msg
}

cv::Mat depth_from_image(const sensor_msgs::Image& msg, const std::string& topic) {
  check_layout(msg, topic);
  const std::string& e = msg.encoding;
  if (e == enc::TYPE_16UC1 || e == enc::MONO16) return metres_from_mm(to_cv(msg, topic, ""));
  if (e == enc::TYPE_32FC1) return metres_from_float(to_cv(msg, topic, ""));
  throw IoError(fmt::format("topic '{}': depth encoding '{}' is not supported (16UC1 in mm, 32FC1 in m)", topic, e));
}

cv::Mat color_from_compressed(const sensor_msgs::CompressedImage& msg, const std::string& topic) {
  if (msg.format.find("compressedDepth") != std::string::npos)
    throw IoError(fmt::format("topic '{}': is compressed depth ('{}'), not colour", topic, msg.format));
  return decode(msg.data, 0, cv::IMREAD_COLOR, topic, msg.format);
}

cv::Mat depth_from_compressed(const sensor_msgs::CompressedImage& msg, const std::string& topic) {
  const std::string& f = msg.format;
  if (f.find("compressedDepth") == std::string::npos) {
    // A plain 16-bit png, as some drivers publish: millimetres.
    const cv::Mat m = decode(msg.data, 0, cv::IMREAD_UNCHANGED, topic, f);
    if (m.type() != CV_16UC1)
      throw IoError(fmt::format("topic '{}': compressed depth ('{}') is not a 16-bit single-channel image", topic, f));
    return metres_from_mm(m);
  }
  // image_transport's compressed_depth header: int32 format, float quantA, float quantB.
  constexpr size_t kHeader = 12;
  if (msg.data.size() <= kHeader)
    throw IoError(fmt::format("topic '{}': compressedDepth message of {} bytes is too short", topic, msg.data.size()));
  float quant[2];
  std::memcpy(quant, msg.data.data() + 4, sizeof quant);
  const cv::Mat m = decode(msg.data, kHeader, cv::IMREAD_UNCHANGED, topic, f);
  if (m.type() != CV_16UC1)
    throw IoError(fmt::format("topic '{}': compressedDepth ('{}') does not hold a 16-bit image", topic, f));
  if (f.rfind("16UC1", 0) == 0) return metres_from_mm(m);
  if (f.rfind("32FC1", 0) != 0)
    throw IoError(fmt::format("topic '{}': compressedDepth format '{}' is not 16UC1 or 32FC1", topic, f));
  // 32FC1 is stored as quantised inverse depth: z = A / (v - B), 0 = no depth.
  cv::Mat out(m.size(), CV_32FC1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int r = 0; r < m.rows; ++r) {
    const uint16_t* s = m.ptr<uint16_t>(r);
    float* d = out.ptr<float>(r);
    for (int c = 0; c < m.cols; ++c) {
      const float z = s[c] ? quant[0] / ((float)s[c] - quant[1]) : nan;
      d[c] = (std::isfinite(z) && z > 0.f) ? z : nan;
    }
  }
  return out;
}

PinholeCamera camera_from_info(const sensor_msgs::CameraInfo& msg, const std::string& topic) {
  const auto& K = msg.K;
  if (!(K[0] > 0) || !(K[4] > 0) || msg.width == 0 || msg.height == 0)
    throw IoError(fmt::format("topic '{}': CameraInfo has no calibration (K = [{} ... {}], {}x{})", topic, K[0], K[4],
                              msg.width, msg.height));
  std::array<double, 5> dist{0, 0, 0, 0, 0};
  const auto& D = msg.D;
  const bool radtan = msg.distortion_model == "plumb_bob" || msg.distortion_model == "rational_polynomial";
  bool extra = false;
  for (size_t i = 5; i < D.size(); ++i) extra |= D[i] != 0.0;
  bool any = false;
  for (double d : D) any |= d != 0.0;
  if (any && (!radtan || extra))
    throw IoError(fmt::format("topic '{}': distortion model '{}' with {} coefficients is not supported (plumb_bob: "
                              "k1 k2 p1 p2 k3)",
                              topic, msg.distortion_model, D.size()));
  for (size_t i = 0; i < 5 && i < D.size(); ++i) dist[i] = D[i];
  return PinholeCamera((int)msg.width, (int)msg.height, K[0], K[4], K[2], K[5], dist);
}

sensor_msgs::Image image_from_depth_m(const cv::Mat& depth_m, const std::string& frame_id, double stamp_s) {
  std_msgs::Header h;
  h.frame_id = frame_id;
  h.stamp = ros::Time(stamp_s);
  sensor_msgs::Image msg;
  cv_bridge::CvImage(h, enc::TYPE_32FC1, depth_m).toImageMsg(msg);
  return msg;
}

sensor_msgs::Image image_from_bgr(const cv::Mat& bgr, const std::string& encoding, const std::string& frame_id,
                                  double stamp_s) {
  std_msgs::Header h;
  h.frame_id = frame_id;
  h.stamp = ros::Time(stamp_s);
  sensor_msgs::Image msg;
  cv::Mat img;  // never the caller's buffer: cvtColor would write into it
  if (encoding == enc::RGB8) cv::cvtColor(bgr, img, cv::COLOR_BGR2RGB);
  else if (encoding == enc::MONO8) cv::cvtColor(bgr, img, cv::COLOR_BGR2GRAY);
  else if (encoding == enc::BGR8) img = bgr;
  else throw Error(fmt::format("image_from_bgr: encoding '{}' is not rgb8, bgr8 or mono8", encoding));
  cv_bridge::CvImage(h, encoding, img).toImageMsg(msg);
  return msg;
}

}  // namespace seamesh::ros_io
