#include "seamesh/stereo/subpixel_refine.h"

#include <fmt/format.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"

namespace seamesh {

cv::Mat refine_disparity_subpixel(const cv::Mat& left, const cv::Mat& right, const cv::Mat& disp,
                                  const SubpixelRefineOptions& o) {
  if (left.type() != CV_8UC1 || right.type() != CV_8UC1 || disp.type() != CV_32FC1 || left.size() != right.size() ||
      left.size() != disp.size() || o.window < 1 || o.window % 2 == 0)
    throw Error(fmt::format("refine_disparity_subpixel: needs two CV_8UC1 images and a CV_32FC1 disparity of one size "
                            "and an odd window (got window {})",
                            o.window));
  cv::Mat L, R, Lx;
  left.convertTo(L, CV_32F);
  right.convertTo(R, CV_32F);
  cv::Sobel(L, Lx, CV_32F, 1, 0, 3, 1.0 / 8.0);  // grey levels per px
  const cv::Mat valid = disp == disp;          // not NaN
  cv::Mat d = disp.clone();
  d.setTo(0.0f, ~valid);
  const cv::Size win(o.window, o.window);
  cv::Mat Lxx, sxx;
  cv::multiply(Lx, Lx, Lxx);
  Lxx.setTo(0.0f, ~valid);
  cv::boxFilter(Lxx, sxx, CV_32F, win, cv::Point(-1, -1), false);
  cv::Mat mx(d.size(), CV_32F), my(d.size(), CV_32F), warped, e, lxe, sxe;
  for (int y = 0; y < my.rows; ++y) my.row(y).setTo((float)y);
  cv::Mat out = d.clone();
  for (int it = 0; it < o.iterations; ++it) {
    for (int y = 0; y < d.rows; ++y) {
      const float* dp = out.ptr<float>(y);
      float* m = mx.ptr<float>(y);
      for (int x = 0; x < d.cols; ++x) m[x] = (float)x - dp[x];
    }
    cv::remap(R, warped, mx, my, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    cv::subtract(warped, L, e);
    cv::multiply(Lx, e, lxe);
    lxe.setTo(0.0f, ~valid);
    cv::boxFilter(lxe, sxe, CV_32F, win, cv::Point(-1, -1), false);
    for (int y = 0; y < d.rows; ++y) {
      const float* a = sxe.ptr<float>(y);
      const float* b = sxx.ptr<float>(y);
      const float* d0 = d.ptr<float>(y);
      const uchar* v = valid.ptr<uchar>(y);
      float* dp = out.ptr<float>(y);
      for (int x = 0; x < d.cols; ++x) {
        if (!v[x] || b[x] < 1e-3f) continue;
        const float next = dp[x] + a[x] / b[x];
        if (std::abs(next - d0[x]) <= o.max_step_px) dp[x] = next;
      }
    }
  }
  out.setTo(std::numeric_limits<float>::quiet_NaN(), ~valid);
  return out;
}

}  // namespace seamesh
