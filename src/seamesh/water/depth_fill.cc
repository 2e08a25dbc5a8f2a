#include "seamesh/water/depth_fill.h"

#include <opencv2/imgproc.hpp>
#include <vector>

#include "seamesh/core/error.h"

namespace seamesh {

cv::Mat fill_invalid_depth(const cv::Mat& depth_m, float fallback_m) {
  SEAMESH_CHECK(depth_m.type() == CV_32FC1, "depth must be CV_32F");
  cv::Mat out = depth_m.clone();
  cv::Mat val(depth_m.size(), CV_32F), w(depth_m.size(), CV_32F);
  bool any_invalid = false, any_valid = false;
  for (int y = 0; y < depth_m.rows; ++y) {
    const float* d = depth_m.ptr<float>(y);
    float* v = val.ptr<float>(y);
    float* ww = w.ptr<float>(y);
    for (int x = 0; x < depth_m.cols; ++x) {
      bool ok = depth_valid(d[x]);
      v[x] = ok ? d[x] : 0.f;
      ww[x] = ok ? 1.f : 0.f;
      any_invalid |= !ok;
      any_valid |= ok;
    }
  }
  if (!any_invalid) return out;
  if (!any_valid) {
    out.setTo(fallback_m);
    return out;
  }
  // Push: a pyramid of weighted sums; pull: coarse estimates fill holes.
  std::vector<cv::Mat> pv{val}, pw{w};
  while (pv.back().cols > 1 || pv.back().rows > 1) {
    cv::Size s((pv.back().cols + 1) / 2, (pv.back().rows + 1) / 2);
    cv::Mat v2, w2;
    cv::resize(pv.back(), v2, s, 0, 0, cv::INTER_AREA);
    cv::resize(pw.back(), w2, s, 0, 0, cv::INTER_AREA);
    pv.push_back(v2);
    pw.push_back(w2);
  }
  // Normalised estimate at each level, coarse-to-fine fill of unsupported cells.
  cv::Mat est;
  for (int l = static_cast<int>(pv.size()) - 1; l >= 0; --l) {
    cv::Mat e(pv[l].size(), CV_32F);
    cv::Mat up;
    if (!est.empty()) cv::resize(est, up, pv[l].size(), 0, 0, cv::INTER_LINEAR);
    for (int y = 0; y < e.rows; ++y) {
      const float* v = pv[l].ptr<float>(y);
      const float* ww = pw[l].ptr<float>(y);
      float* ee = e.ptr<float>(y);
      const float* uu = up.empty() ? nullptr : up.ptr<float>(y);
      for (int x = 0; x < e.cols; ++x) {
        if (ww[x] > 1e-6f)
          ee[x] = uu ? (v[x] + (1.f - std::min(ww[x], 1.f)) * uu[x]) / (ww[x] + (1.f - std::min(ww[x], 1.f)))
                     : v[x] / ww[x];
        else
          ee[x] = uu ? uu[x] : fallback_m;
      }
    }
    est = e;
  }
  for (int y = 0; y < out.rows; ++y) {
    float* o = out.ptr<float>(y);
    const float* e = est.ptr<float>(y);
    for (int x = 0; x < out.cols; ++x)
      if (!depth_valid(o[x])) o[x] = e[x];
  }
  return out;
}

}  // namespace seamesh
