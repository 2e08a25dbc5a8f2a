#include "seamesh/io/depth_image.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

cv::Mat read_checked(const std::string& path, int flags, const char* what) {
  if (!std::filesystem::exists(path)) throw IoError(fmt::format("{} image '{}' does not exist", what, path));
  cv::Mat m;
  try {
    m = cv::imread(path, flags);
  } catch (const cv::Exception& e) {
    throw IoError(fmt::format("{} image '{}' cannot be decoded: {}", what, path, e.msg));
  }
  if (m.empty()) throw IoError(fmt::format("{} image '{}' is empty or cannot be decoded", what, path));
  return m;
}

std::string pixel_type_name(const cv::Mat& m) {
  const char* depth = "unknown-type";
  switch (m.depth()) {
    case CV_8U: depth = "8-bit"; break;
    case CV_8S: depth = "8-bit signed"; break;
    case CV_16U: depth = "16-bit"; break;
    case CV_16S: depth = "16-bit signed"; break;
    case CV_32S: depth = "32-bit integer"; break;
    case CV_32F: depth = "32-bit float"; break;
    case CV_64F: depth = "64-bit float"; break;
    default: break;
  }
  return fmt::format("{} with {} channel{}", depth, m.channels(), m.channels() == 1 ? "" : "s");
}

}  // namespace

cv::Mat load_color_image(const std::string& path) {
  cv::Mat m = read_checked(path, cv::IMREAD_UNCHANGED, "colour");
  if (m.depth() == CV_16U) m.convertTo(m, CV_8U, 1.0 / 257.0);
  if (m.depth() == CV_32F) m.convertTo(m, CV_8U, 255.0);
  if (m.depth() != CV_8U) throw IoError(fmt::format("colour image '{}' has an unsupported pixel type", path));
  if (m.channels() == 1) cv::cvtColor(m, m, cv::COLOR_GRAY2BGR);
  else if (m.channels() == 4) cv::cvtColor(m, m, cv::COLOR_BGRA2BGR);
  else if (m.channels() != 3) throw IoError(fmt::format("colour image '{}' has {} channels", path, m.channels()));
  return m;
}

cv::Mat load_depth_image(const std::string& path, double depth_factor) {
  // Read unchanged: a grey conversion would turn a colour or 8-bit image into
  // plausible-looking raw depth, read silently as nonsense.
  cv::Mat raw = read_checked(path, cv::IMREAD_UNCHANGED, "depth");
  const int t = raw.type();
  if (t != CV_16UC1 && t != CV_32FC1 && t != CV_64FC1)
    throw IoError(fmt::format("depth image '{}' is {}; expected 16-bit single-channel (value / DepthMapFactor = "
                              "metres) or 32-bit float metres",
                              path, pixel_type_name(raw)));
  cv::Mat out(raw.size(), CV_32FC1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  if (t != CV_16UC1) {
    cv::Mat f;
    raw.convertTo(f, CV_32F);
    for (int r = 0; r < f.rows; ++r) {
      const float* s = f.ptr<float>(r);
      float* d = out.ptr<float>(r);
      for (int c = 0; c < f.cols; ++c) d[c] = (std::isfinite(s[c]) && s[c] > 0.f) ? s[c] : nan;
    }
    return out;
  }
  if (!(depth_factor > 0)) throw IoError(fmt::format("depth image '{}': depth factor must be > 0", path));
  const float inv = (float)(1.0 / depth_factor);
  for (int r = 0; r < raw.rows; ++r) {
    const uint16_t* s = raw.ptr<uint16_t>(r);
    float* d = out.ptr<float>(r);
    for (int c = 0; c < raw.cols; ++c) d[c] = s[c] > 0 ? s[c] * inv : nan;
  }
  return out;
}

cv::Mat depth_to_u16(const cv::Mat& depth_m, double depth_factor, size_t* overflow) {
  if (depth_m.type() != CV_32FC1)
    throw Error(fmt::format("depth_to_u16: depth must be CV_32FC1 metres, got type {}", depth_m.type()));
  if (!(depth_factor > 0.0) || !std::isfinite(depth_factor))
    throw Error(fmt::format("depth_to_u16: depth factor {} must be positive", depth_factor));
  cv::Mat out(depth_m.size(), CV_16U, cv::Scalar(0));
  size_t over = 0;
  for (int y = 0; y < depth_m.rows; ++y) {
    const float* d = depth_m.ptr<float>(y);
    uint16_t* o = out.ptr<uint16_t>(y);
    for (int x = 0; x < depth_m.cols; ++x) {
      if (!std::isfinite(d[x]) || d[x] <= 0) continue;
      const double v = std::round(d[x] * depth_factor);
      if (v > 65535.0) {
        ++over;
        continue;
      }
      o[x] = (uint16_t)v;
    }
  }
  if (overflow) *overflow += over;
  return out;
}

double median_depth_m(const cv::Mat& depth_m) {
  std::vector<float> v;
  v.reserve(depth_m.total() / 4);
  for (int r = 0; r < depth_m.rows; r += 2) {
    const float* p = depth_m.ptr<float>(r);
    for (int c = 0; c < depth_m.cols; c += 2)
      if (std::isfinite(p[c])) v.push_back(p[c]);
  }
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace seamesh
