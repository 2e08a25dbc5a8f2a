#include "seamesh/eval/depth_error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

constexpr double kAbsBinM = 1e-4, kDispBinPx = 0.005;
constexpr size_t kBins = 200000;  // 20 m and 1000 px; larger errors land in the last bin

double hist_median(const std::vector<size_t>& h, size_t n, double bin) {
  if (n == 0) return 0;
  size_t acc = 0;
  for (size_t i = 0; i < h.size(); ++i) {
    acc += h[i];
    if (2 * acc >= n) return (i + 0.5) * bin;
  }
  return (h.size() - 0.5) * bin;
}

}  // namespace

DepthErrorAccumulator::DepthErrorAccumulator(double bf) : bf_(bf), abs_hist_(kBins, 0), disp_hist_(kBins, 0) {
  if (!(bf > 0)) throw Error(fmt::format("depth evaluation: bf must be above 0, got {}", bf));
}

void DepthErrorAccumulator::add(const cv::Mat& est, const cv::Mat& truth) {
  if (est.type() != CV_32FC1 || truth.type() != CV_32FC1 || est.size() != truth.size())
    throw Error(fmt::format("depth evaluation: estimate {}x{} and truth {}x{} must be CV_32F maps of one size",
                            est.cols, est.rows, truth.cols, truth.rows));
  for (int y = 0; y < est.rows; ++y) {
    const float* e = est.ptr<float>(y);
    const float* t = truth.ptr<float>(y);
    for (int x = 0; x < est.cols; ++x) {
      if (!(t[x] > 0)) continue;
      ++truth_;
      if (!(e[x] > 0)) continue;
      ++compared_;
      const double abs_m = std::abs((double)e[x] - t[x]);
      const double disp = std::abs(bf_ / e[x] - bf_ / t[x]);
      if (disp > 1.0) ++bad1_;
      if (abs_m > 0.05 * t[x]) ++bad5_;
      ++abs_hist_[std::min(kBins - 1, (size_t)(abs_m / kAbsBinM))];
      ++disp_hist_[std::min(kBins - 1, (size_t)(disp / kDispBinPx))];
    }
  }
}

DepthErrorStats DepthErrorAccumulator::stats() const {
  DepthErrorStats s;
  s.truth_pixels = truth_;
  s.compared = compared_;
  s.density = truth_ ? (double)compared_ / truth_ : 0;
  s.bad_1px = compared_ ? (double)bad1_ / compared_ : 0;
  s.bad_5pct = compared_ ? (double)bad5_ / compared_ : 0;
  s.median_abs_m = hist_median(abs_hist_, compared_, kAbsBinM);
  s.median_disp_px = hist_median(disp_hist_, compared_, kDispBinPx);
  return s;
}

}  // namespace seamesh
