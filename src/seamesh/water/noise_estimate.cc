#include "seamesh/water/noise_estimate.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "seamesh/core/error.h"

namespace seamesh {

void NoiseEstimateOptions::check() const {
  if (stride < 1 || stride > 64) throw Error("noise estimate: stride must be in [1,64]");
  if (min_bin_samples < 5) throw Error("noise estimate: min_bin_samples must be >= 5");
}

NoiseModel estimate_noise(const cv::Mat& bgr, const NoiseEstimateOptions& o) {
  o.check();
  if (bgr.empty() || (bgr.type() != CV_8UC3 && bgr.type() != CV_8UC1))
    throw Error("noise estimate: image must be non-empty CV_8UC3 or CV_8UC1");
  const int nc = bgr.channels();
  NoiseModel nm;
  if (bgr.rows < 3 || bgr.cols < 3) return nm;
  constexpr int kLevels = 16, kHist = 256;  // |response| above kHist - 1 is texture: counted, not resolved
  // Per channel (BGR plane) and level: histogram of |response|, sum of means.
  std::vector<int> hist(3 * kLevels * kHist, 0);
  std::vector<double> level_sum(3 * kLevels, 0.0);
  std::vector<int> level_n(3 * kLevels, 0);
  const int s = o.stride;
  for (int y = 1; y + 1 < bgr.rows; y += s) {
    const uchar* up = bgr.ptr<uchar>(y - 1);
    const uchar* mid = bgr.ptr<uchar>(y);
    const uchar* dn = bgr.ptr<uchar>(y + 1);
    for (int x = 1; x + 1 < bgr.cols; x += s)
      for (int c = 0; c < nc; ++c) {
        const int l = nc * (x - 1) + c, m = nc * x + c, r = nc * (x + 1) + c;
        const int corners = up[l] + up[r] + dn[l] + dn[r], edges = up[m] + dn[m] + mid[l] + mid[r];
        const int h = std::abs(corners - 2 * edges + 4 * mid[m]);
        const int mean9 = corners + edges + mid[m];
        const int lv = std::min(kLevels - 1, mean9 / (9 * 16));
        const int k = c * kLevels + lv;
        ++hist[k * kHist + std::min(h, kHist - 1)];
        level_sum[k] += mean9 / 9.0;
        ++level_n[k];
      }
  }
  for (int c = 0; c < nc; ++c) {
    // Per level: variance from the interpolated first quartile of |h|.
    std::vector<double> xs, vs, ws;
    for (int lv = 0; lv < kLevels; ++lv) {
      const int k = c * kLevels + lv;
      const int n = level_n[k];
      if (n < o.min_bin_samples) continue;
      const double mean = level_sum[k] / n;
      if (mean < 4 || mean > 251) continue;
      const int* hk = &hist[k * kHist];
      // |h| = 0 is one cell [0, 0.5) of the folded distribution, value j >= 1
      // is [j - 0.5, j + 0.5).
      const double target = 0.25 * n;
      double below = 0, q = -1;
      for (int j = 0; j < kHist - 1; ++j) {
        const double lo = j == 0 ? 0.0 : j - 0.5, hi = j + 0.5;
        if (below + hk[j] >= target && hk[j] > 0) {
          q = lo + (target - below) / hk[j] * (hi - lo);
          break;
        }
        below += hk[j];
      }
      if (q < 0) continue;  // the quartile is in the overflow cell: texture
      const double sigma_h = q / 0.3186;
      xs.push_back(mean);
      vs.push_back(sigma_h * sigma_h / 36.0);
      ws.push_back(n);
    }
    if (xs.empty()) continue;
    // Weighted least squares v = a x + b with a, b >= 0.
    double sw = 0, sx = 0, sv = 0, sxx = 0, sxv = 0;
    for (size_t i = 0; i < xs.size(); ++i) {
      sw += ws[i];
      sx += ws[i] * xs[i];
      sv += ws[i] * vs[i];
      sxx += ws[i] * xs[i] * xs[i];
      sxv += ws[i] * xs[i] * vs[i];
    }
    const double det = sw * sxx - sx * sx;
    double a = det > 1e-9 * sw * sw ? (sw * sxv - sx * sv) / det : 0.0, b = (sv - a * sx) / sw;
    if (a < 0) {
      a = 0;
      b = sv / sw;
    }
    if (b < 0) {
      b = 0;
      a = sxx > 0 ? std::max(0.0, sxv / sxx) : 0.0;
    }
    nm.a[nc == 3 ? 2 - c : 0] = a;
    nm.b[nc == 3 ? 2 - c : 0] = b;
    nm.valid = true;
  }
  return nm;
}

}  // namespace seamesh
