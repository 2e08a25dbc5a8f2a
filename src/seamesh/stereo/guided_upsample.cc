#include "seamesh/stereo/guided_upsample.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "seamesh/core/error.h"

namespace seamesh {

cv::Mat upsample_disparity_guided(const cv::Mat& dc, const cv::Mat& gc, const cv::Mat& gf,
                                  const GuidedUpsampleOptions& o) {
  const int f = o.factor;
  if (dc.type() != CV_32FC1 || gc.type() != CV_8UC1 || gf.type() != CV_8UC1 || f < 1)
    throw Error("upsample_disparity_guided: expects CV_32FC1 disparity and CV_8UC1 guides");
  if (gc.size() != dc.size() || gf.cols != dc.cols * f || gf.rows != dc.rows * f)
    throw Error(fmt::format("upsample_disparity_guided: disparity {}x{}, coarse guide {}x{}, fine guide {}x{} (factor {})",
                            dc.cols, dc.rows, gc.cols, gc.rows, gf.cols, gf.rows, f));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cv::Mat out(gf.size(), CV_32F);
  const int W = dc.cols, H = dc.rows;
  // Per fine column: the two coarse columns around its centre and the weight of the second.
  std::vector<int> j0s(gf.cols), j1s(gf.cols);
  std::vector<float> wxs(gf.cols);
  for (int x = 0; x < gf.cols; ++x) {
    const double u = (x + 0.5) / f - 0.5;
    j0s[x] = std::clamp((int)std::floor(u), 0, W - 1);
    j1s[x] = std::min(j0s[x] + 1, W - 1);
    wxs[x] = (float)std::clamp(u - j0s[x], 0.0, 1.0);
  }
  const float smooth_px = (float)o.smooth_px, smooth_rel = (float)o.smooth_rel;
  const int max_diff = (int)std::floor(o.max_guide_diff);
  for (int y = 0; y < gf.rows; ++y) {
    // Fine pixel centre in coarse pixel coordinates.
    const double v = (y + 0.5) / f - 0.5;
    const int i0 = std::clamp((int)std::floor(v), 0, H - 1), i1 = std::min(i0 + 1, H - 1);
    const float wy = (float)std::clamp(v - i0, 0.0, 1.0);
    const float* d0 = dc.ptr<float>(i0);
    const float* d1 = dc.ptr<float>(i1);
    const uchar* g0 = gc.ptr<uchar>(i0);
    const uchar* g1 = gc.ptr<uchar>(i1);
    const uchar* gy = gf.ptr<uchar>(y);
    float* dst = out.ptr<float>(y);
    for (int x = 0; x < gf.cols; ++x) {
      const int j0 = j0s[x], j1 = j1s[x];
      const float wx = wxs[x];
      const float d[4] = {d0[j0], d0[j1], d1[j0], d1[j1]};
      const float w[4] = {(1 - wx) * (1 - wy), wx * (1 - wy), (1 - wx) * wy, wx * wy};
      const int g[4] = {g0[j0], g0[j1], g1[j0], g1[j1]};
      float lo = std::numeric_limits<float>::infinity(), hi = -lo, sum = 0, wsum = 0;
      int best = -1, best_diff = 1 << 30;
      for (int k = 0; k < 4; ++k) {
        if (std::isnan(d[k])) continue;
        lo = std::min(lo, d[k]);
        hi = std::max(hi, d[k]);
        sum += w[k] * d[k];
        wsum += w[k];
        const int diff = std::abs(g[k] - (int)gy[x]);
        if (diff < best_diff) best_diff = diff, best = k;
      }
      if (best < 0) {
        dst[x] = nan;
      } else if (hi - lo <= std::max(smooth_px, smooth_rel * hi) && wsum > 0.25f) {
        dst[x] = sum / wsum;
      } else {
        dst[x] = best_diff <= max_diff ? d[best] : nan;
      }
    }
  }
  return out;
}

}  // namespace seamesh
