#include "seamesh/stereo/block_subpixel.h"

#include <fmt/format.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "seamesh/core/error.h"

namespace seamesh {

std::optional<double> equiangular_offset(double cm, double c0, double cp) {
  // Under a V of slope s with its minimum at t, the farther neighbour is
  // s (1 + |t|) above and the middle s |t| above the minimum: the rise is s.
  const double rise = std::max(cm, cp) - c0;
  if (!(rise > 0)) return std::nullopt;
  const double t = (cm - cp) / (2 * rise);
  if (std::abs(t) > 1) return std::nullopt;
  return t;
}

std::optional<double> parabola_offset(double cm, double c0, double cp) {
  const double curvature = cm - 2 * c0 + cp;
  if (!(curvature > 0)) return std::nullopt;
  const double t = (cm - cp) / (2 * curvature);
  if (std::abs(t) > 1) return std::nullopt;
  return t;
}

namespace {

constexpr int kTile = 32;    // output pixels per tile side: larger tiles spend less on the window margin, more on disparities
constexpr int kSamples = 5;  // whole disparities per pixel: rounded input - 2 .. + 2
constexpr int kHalf = kSamples / 2;

// The whole disparity nearest each pixel's input, or -1 where the input has
// none or the window at any of its samples leaves an image.
cv::Mat_<int> centre_disparities(const cv::Mat& disp, int r, int* max_d) {
  const int W = disp.cols, H = disp.rows;
  cv::Mat_<int> d0(disp.size(), -1);
  *max_d = 0;
  for (int y = r; y < H - r; ++y) {
    const float* d = disp.ptr<float>(y);
    int* c = d0[y];
    for (int x = r; x < W - r; ++x) {
      if (!(d[x] >= kHalf - 0.5f && d[x] < (float)W)) continue;  // NaN fails too
      const int D = (int)(d[x] + 0.5f);
      if (x - r - (D + kHalf) < 0) continue;
      c[x] = D;
      *max_d = std::max(*max_d, D);
    }
  }
  return d0;
}

// |l - r| or (l - r)^2 for n pixels of a row; 8-bit differences and their squares fit 16 bits unsigned.
template <bool kSquared>
void pixel_costs(const uint8_t* l, const uint8_t* r, int n, uint16_t* e) {
  int j = 0;
#if CV_SIMD128
  for (; j + 16 <= n; j += 16) {
    const cv::v_uint8x16 d = cv::v_absdiff(cv::v_load(l + j), cv::v_load(r + j));
    cv::v_uint16x8 lo, hi;
    cv::v_expand(d, lo, hi);
    if (kSquared) {
      lo = cv::v_mul_wrap(lo, lo);
      hi = cv::v_mul_wrap(hi, hi);
    }
    cv::v_store(e + j, lo);
    cv::v_store(e + j + 8, hi);
  }
  for (; j + 8 <= n; j += 8) {
    cv::v_uint16x8 d = cv::v_absdiff(cv::v_load_expand(l + j), cv::v_load_expand(r + j));
    if (kSquared) d = cv::v_mul_wrap(d, d);
    cv::v_store(e + j, d);
  }
#endif
  for (; j < n; ++j) {
    const int v = std::abs((int)l[j] - (int)r[j]);
    e[j] = (uint16_t)(kSquared ? v * v : v);
  }
}

// Window costs of one tile at whole disparities lo .. lo + n - 1 (those the
// tile's pixels need): cost[(D - lo) x kTile x kTile + pixel].
struct TileCosts {
  int r = 0, tx0 = 0, tx1 = 0, ty0 = 0, ty1 = 0, lo = 0;
  std::vector<uint16_t> e;    // per row and column of the tile and its margin: the pixel's cost
  std::vector<int32_t> col;   // per column: the window's column sum
  std::vector<int32_t> cost;

  template <bool kSquared>
  void add(const cv::Mat& L, const cv::Mat& R, int D) {
    const int W = L.cols, H = L.rows, w = kTile + 2 * r;
    const int cx0 = tx0 - r, cx1 = tx1 + r;
    const int ca = std::max(cx0, D), cb = std::min(cx1, W);  // columns where both images are defined
    const int ya = std::max(ty0, r), yb = std::min(ty1, H - r);
    if (ya >= yb || ca >= cb) return;
    // The pixels' costs over the tile and its margin; e row i is image row ya - r + i, column j is ca + j.
    const int rows = yb - ya + 2 * r, n = cb - ca, i0 = ca - cx0;
    for (int i = 0; i < rows; ++i)
      pixel_costs<kSquared>(L.ptr<uint8_t>(ya - r + i) + ca, R.ptr<uint8_t>(ya - r + i) + (ca - D), n,
                            e.data() + i * w);
    // Column sums over the window's rows (0 outside the images), slid down the tile; window sums along each row.
    std::fill(col.begin(), col.end(), 0);
    int32_t* cs = col.data() + i0;
    for (int i = 0; i <= 2 * r; ++i) {
      const uint16_t* er = e.data() + i * w;
      for (int j = 0; j < n; ++j) cs[j] += er[j];
    }
    int32_t* plane = cost.data() + (size_t)(D - lo) * kTile * kTile;
    for (int y = ya; y < yb; ++y) {
      int32_t* out = plane + (y - ty0) * kTile;
      const int32_t* c = col.data();
      int32_t s = 0;
      for (int j = 0; j < 2 * r; ++j) s += c[j];
      for (int x = 0; x < tx1 - tx0; ++x) {
        s += c[x + 2 * r];
        out[x] = s;
        s -= c[x];
      }
      if (y + 1 == yb) break;
      const uint16_t* add = e.data() + (y - ya + 2 * r + 1) * w;
      const uint16_t* sub = e.data() + (y - ya) * w;
      for (int j = 0; j < n; ++j) cs[j] += (int32_t)add[j] - (int32_t)sub[j];
    }
  }
};

struct Fit {
  BlockCost cost;
  double min_rise;  // the confidence bound on the rise (SAD) or half the curvature (SSD), cost units
  float max_change;

  // The refined disparity of a pixel centred at D from its kSamples costs, NaN when flat, or nullopt (keep the input).
  std::optional<float> operator()(int D, const int32_t* samples, size_t stride) const {
    int32_t c[kSamples];
    for (int k = 0; k < kSamples; ++k) c[k] = samples[k * stride];
    int m = 1;  // the best of the middle three samples
    for (int k = 2; k < kSamples - 1; ++k)
      if (c[k] < c[m]) m = k;
    const double cm = c[m - 1], c0 = c[m], cp = c[m + 1];
    const bool ssd = cost == BlockCost::kSsd;
    if (min_rise > 0 && (ssd ? (cm - 2 * c0 + cp) / 2 : std::max(cm, cp) - c0) < min_rise)
      return std::numeric_limits<float>::quiet_NaN();
    const auto off = ssd ? parabola_offset(cm, c0, cp) : equiangular_offset(cm, c0, cp);
    if (!off) return std::nullopt;
    return (float)(D + (m - kHalf) + *off);
  }
};

// Refines the pixels of one row of tiles in `out`.
void refine_tile_row(const cv::Mat& L, const cv::Mat& R, const cv::Mat_<int>& d0, int max_d, int ty0, int r,
                     const Fit& fit, cv::Mat& out) {
  const int W = L.cols, H = L.rows;
  std::vector<uint8_t> centre(max_d + 1, 0);
  TileCosts t;
  t.r = r;
  t.e.resize((kTile + 2 * r) * (kTile + 2 * r));
  t.col.resize(kTile + 2 * r);
  t.ty0 = ty0;
  t.ty1 = std::min(ty0 + kTile, H);
  for (t.tx0 = 0; t.tx0 < W; t.tx0 += kTile) {
    t.tx1 = std::min(t.tx0 + kTile, W);
    // The whole disparities this tile needs: a few on a surface, two groups at an edge.
    int lo = INT_MAX, hi = -1;
    for (int y = t.ty0; y < t.ty1; ++y)
      for (int x = t.tx0; x < t.tx1; ++x) {
        const int D = d0(y, x);
        if (D < 0) continue;
        centre[D] = 1;
        lo = std::min(lo, D);
        hi = std::max(hi, D);
      }
    if (hi < 0) continue;
    t.lo = lo - kHalf;
    t.cost.resize((size_t)(hi - lo + kSamples) * kTile * kTile);
    for (int D = lo - kHalf; D <= hi + kHalf; ++D) {
      bool needed = false;
      for (int c = std::max(lo, D - kHalf); c <= std::min(hi, D + kHalf); ++c) needed = needed || centre[c];
      if (!needed) continue;
      if (fit.cost == BlockCost::kSsd) t.add<true>(L, R, D);
      else t.add<false>(L, R, D);
    }
    for (int c = lo; c <= hi; ++c) centre[c] = 0;
    for (int y = t.ty0; y < t.ty1; ++y) {
      float* dst = out.ptr<float>(y);
      for (int x = t.tx0; x < t.tx1; ++x) {
        const int D = d0(y, x);
        if (D < 0) continue;
        const int32_t* c = t.cost.data() + (size_t)(D - kHalf - t.lo) * kTile * kTile + (y - t.ty0) * kTile + (x - t.tx0);
        const auto v = fit(D, c, (size_t)kTile * kTile);
        if (v && !(std::abs(*v - dst[x]) > fit.max_change)) dst[x] = *v;  // NaN (flat) is taken
      }
    }
  }
}

}  // namespace

cv::Mat refine_disparity_block(const cv::Mat& L, const cv::Mat& R, const cv::Mat& disp, const BlockSubpixelOptions& o) {
  if (L.type() != CV_8UC1 || R.type() != CV_8UC1 || disp.type() != CV_32FC1 || L.size() != R.size() ||
      L.size() != disp.size() || o.window < 1 || o.window % 2 == 0)
    throw Error(fmt::format("refine_disparity_block: needs two CV_8UC1 images and a CV_32FC1 disparity of one size "
                            "and an odd window (got {}x{}, {}x{}, {}x{}, window {})",
                            L.cols, L.rows, R.cols, R.rows, disp.cols, disp.rows, o.window));
  const int r = o.window / 2;
  cv::Mat Ls = L, Rs = R;
  if (o.smooth_sigma_px > 0) {
    cv::GaussianBlur(L, Ls, cv::Size(), o.smooth_sigma_px);
    cv::GaussianBlur(R, Rs, cv::Size(), o.smooth_sigma_px);
  }
  int max_d = 0;
  const cv::Mat_<int> d0 = centre_disparities(disp, r, &max_d);
  cv::Mat out = disp.clone();
  const double n = (double)o.window * o.window;
  // SSD: half the curvature is n x the mean squared gradient; SAD: the rise is n x the mean absolute one.
  const Fit fit{o.cost, o.cost == BlockCost::kSsd ? n * o.min_slope * o.min_slope : n * o.min_slope,
                (float)o.max_change_px};
  // Rows of tiles are independent: OpenCV's threads share them, and the result does not depend on how.
  const int rows = (L.rows + kTile - 1) / kTile;
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) refine_tile_row(Ls, Rs, d0, max_d, i * kTile, r, fit, out);
  });
  return out;
}

}  // namespace seamesh
