#include "seamesh/water/track_snr.h"

#include <algorithm>
#include <cstdint>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

// Noise power of the fine band (pixel - 3x3 mean) of white noise of unit variance.
constexpr double kFineNoise = 8.0 / 9.0;

cv::Size cell_grid(const cv::Size& s) {
  return {(s.width + kSnrCellPx - 1) / kSnrCellPx, (s.height + kSnrCellPx - 1) / kSnrCellPx};
}

// Per cell, from every second row (y even): the sum of 81 x the squared
// fine band, the sum of the luma and the sample count (replicated borders).
struct CellSums {
  std::vector<double> band, level;
  std::vector<int> n;
};
CellSums fine_band_sums(const cv::Mat& luma) {
  const int W = luma.cols, H = luma.rows;
  const cv::Size g = cell_grid(luma.size());
  CellSums s{std::vector<double>(g.area(), 0.0), std::vector<double>(g.area(), 0.0), std::vector<int>(g.area(), 0)};
  std::vector<int16_t> vbuf(W + 2);
  std::vector<int32_t> d2(W), lv(W);
  int16_t* v = vbuf.data() + 1;
  for (int y = 0; y < H; y += 2) {
    const uchar* a = luma.ptr<uchar>(std::max(0, y - 1));
    const uchar* b = luma.ptr<uchar>(y);
    const uchar* c = luma.ptr<uchar>(std::min(H - 1, y + 1));
    for (int x = 0; x < W; ++x) v[x] = static_cast<int16_t>(a[x] + b[x] + c[x]);
    v[-1] = v[0];
    v[W] = v[W - 1];
    for (int x = 0; x < W; ++x) {
      const int32_t d = 9 * b[x] - (v[x - 1] + v[x] + v[x + 1]);
      d2[x] = d * d;
    }
    const int row = (y / kSnrCellPx) * g.width;
    for (int cx = 0; cx < g.width; ++cx) {
      const int x0 = cx * kSnrCellPx, x1 = std::min(W, x0 + kSnrCellPx);
      int64_t e = 0, l = 0;
      for (int x = x0; x < x1; ++x) {
        e += d2[x];
        l += b[x];
      }
      s.band[row + cx] += static_cast<double>(e);
      s.level[row + cx] += static_cast<double>(l);
      s.n[row + cx] += x1 - x0;
    }
  }
  return s;
}

// Cell means of an 8-bit image (area average), CV_32F.
cv::Mat cell_means(const cv::Mat& img) {
  cv::Mat m, f;
  cv::resize(img, m, cell_grid(img.size()), 0, 0, cv::INTER_AREA);
  m.convertTo(f, CV_32F);
  return f;
}

// out = f + w (r - f) / 256 per pixel, f = clamp(g raw / 256 + offset, 0, 255), w in 0..256.
void blend_row(const uchar* r, const uchar* raw, const int16_t* off, const uchar* w8, const uint16_t* g, int W,
               uchar* out) {
  for (int x = 0; x < W; ++x) {
    const int f = std::clamp(((g[x] * raw[x] + 128) >> 8) + off[x], 0, 255);
    const int w = w8[x] + (w8[x] >> 7);
    out[x] = static_cast<uchar>(f + (((r[x] - f) * w + 128) >> 8));
  }
}

}  // namespace

cv::Mat detail_snr_cells(const cv::Mat& luma, const NoiseModel& noise) {
  if (luma.empty() || luma.type() != CV_8UC1) throw Error("track snr: the luma must be non-empty CV_8UC1");
  if (!noise.valid) throw Error("track snr: the noise model is not valid");
  const CellSums sums = fine_band_sums(luma);
  cv::Mat snr(cell_grid(luma.size()), CV_32F);
  float* s = snr.ptr<float>();
  for (int i = 0; i < static_cast<int>(sums.n.size()); ++i) {
    const double n = sums.n[i], energy = sums.band[i] / (81.0 * n), level = sums.level[i] / n;
    s[i] = static_cast<float>(std::max(0.0, energy / (kFineNoise * std::max(0.25, noise.var(0, level))) - 1.0));
  }
  return snr;
}

cv::Mat TrackSnrBlender::make(const cv::Mat& raw_luma, const cv::Mat& restored_bgr, const NoiseModel& noise,
                              const cv::Mat& gain_cells) {
  if (restored_bgr.type() != CV_8UC3 || restored_bgr.size() != raw_luma.size())
    throw Error("track snr: the restored image must be CV_8UC3 of the luma's size");
  const cv::Mat snr = detail_snr_cells(raw_luma, noise);
  if (!gain_cells.empty() && (gain_cells.type() != CV_32F || gain_cells.size() != snr.size()))
    throw Error("track snr: the gain grid must be CV_32F, one value per cell");
  cv::Mat w(snr.size(), CV_32F);
  for (int i = 0; i < static_cast<int>(snr.total()); ++i) {
    const float s = snr.ptr<float>()[i];
    w.ptr<float>()[i] = static_cast<float>(s / (s + o_.k));
  }
  cv::GaussianBlur(w, w, {3, 3}, 0, 0, cv::BORDER_REPLICATE);
  if (w_.size() == w.size())
    cv::addWeighted(w_, 1.0 - o_.smoothing, w, o_.smoothing, 0.0, w_);
  else
    w_ = w;

  cv::Mat restored;
  cv::cvtColor(restored_bgr, restored, cv::COLOR_BGR2GRAY);
  // The fallback per cell: the raw luma times min(restoration's gain, o_.gain),
  // moved to the restored luma's cell mean.
  cv::Mat gain(snr.size(), CV_32F, cv::Scalar(o_.gain));
  if (!gain_cells.empty()) cv::min(gain_cells, o_.gain, gain);
  cv::Mat offset, gain256, off16, w8, off_full, gain_full, w_full;
  cv::subtract(cell_means(restored), gain.mul(cell_means(raw_luma)), offset);
  gain.convertTo(gain256, CV_16U, 256.0);
  offset.convertTo(off16, CV_16S);
  w_.convertTo(w8, CV_8U, 255.0);
  const cv::Size full = raw_luma.size();
  cv::resize(gain256, gain_full, full, 0, 0, cv::INTER_LINEAR);
  cv::resize(off16, off_full, full, 0, 0, cv::INTER_LINEAR);
  cv::resize(w8, w_full, full, 0, 0, cv::INTER_LINEAR);
  cv::Mat out(full, CV_8UC1);
  for (int y = 0; y < full.height; ++y)
    blend_row(restored.ptr<uchar>(y), raw_luma.ptr<uchar>(y), off_full.ptr<int16_t>(y), w_full.ptr<uchar>(y),
              gain_full.ptr<uint16_t>(y), full.width, out.ptr<uchar>(y));
  return out;
}

}  // namespace seamesh
