#include "seamesh/water/physical_enhancer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "seamesh/core/error.h"
#include "seamesh/water/depth_fill.h"
#include "seamesh/water/noise_estimate.h"

namespace seamesh {
namespace {

// Half-size of the window of the local luma variance.
constexpr int kVarRadius = 3;
// out[6 j + k] = in[j] for k = 0..5 (a value per 2 pixels spread over
// their interleaved channels); n inputs.
void spread6(const float* in, int n, float* out) {
  int j = 0;
#if defined(__SSE2__)
  for (; j + 4 <= n; j += 4) {
    const __m128 w = _mm_loadu_ps(in + j);
    float* o = out + 6 * j;
    _mm_storeu_ps(o, _mm_shuffle_ps(w, w, _MM_SHUFFLE(0, 0, 0, 0)));
    _mm_storeu_ps(o + 4, _mm_shuffle_ps(w, w, _MM_SHUFFLE(1, 1, 0, 0)));
    _mm_storeu_ps(o + 8, _mm_shuffle_ps(w, w, _MM_SHUFFLE(1, 1, 1, 1)));
    _mm_storeu_ps(o + 12, _mm_shuffle_ps(w, w, _MM_SHUFFLE(2, 2, 2, 2)));
    _mm_storeu_ps(o + 16, _mm_shuffle_ps(w, w, _MM_SHUFFLE(3, 3, 2, 2)));
    _mm_storeu_ps(o + 20, _mm_shuffle_ps(w, w, _MM_SHUFFLE(3, 3, 3, 3)));
  }
#endif
  for (; j < n; ++j)
    for (int k = 0; k < 6; ++k) out[6 * j + k] = in[j];
}

// sy[x] += l[x] and syy[x] += l[x]^2 (kAdd) or -= (!kAdd), x < W. In
// 16-bit lanes where SSE2 has no 32-bit multiply (l^2 <= 65025 fits
// unsigned).
template <bool kAdd>
void accumulate_row(const uchar* l, int W, int32_t* sy, int32_t* syy) {
  int x = 0;
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  auto acc = [](int32_t* p, __m128i v) {
    const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(p), kAdd ? _mm_add_epi32(a, v) : _mm_sub_epi32(a, v));
  };
  for (; x + 16 <= W; x += 16) {
    const __m128i px = _mm_loadu_si128(reinterpret_cast<const __m128i*>(l + x));
    for (int h = 0; h < 2; ++h) {
      const __m128i v = h == 0 ? _mm_unpacklo_epi8(px, zero) : _mm_unpackhi_epi8(px, zero);
      const __m128i q = _mm_mullo_epi16(v, v);
      const int k = x + 8 * h;
      acc(sy + k, _mm_unpacklo_epi16(v, zero));
      acc(sy + k + 4, _mm_unpackhi_epi16(v, zero));
      acc(syy + k, _mm_unpacklo_epi16(q, zero));
      acc(syy + k + 4, _mm_unpackhi_epi16(q, zero));
    }
  }
#endif
  for (; x < W; ++x) {
    const int32_t v = l[x];
    sy[x] += kAdd ? v : -v;
    syy[x] += kAdd ? v * v : -v * v;
  }
}

// The coarse band of one luma row, squared: (mean3 - mean5)^2 per pixel
// (3x3 and 5x5 means, replicated borders). r: the luma rows y - 2 .. y + 2
// (clamped); s3, s5: scratch of W + 4 each (16-bit sums: 25 * 255 fits).
void coarse_energy_row(const uchar* const* r, int W, uint16_t* s3, uint16_t* s5, float* out) {
  uint16_t* a = s3 + 2;
  uint16_t* b = s5 + 2;
  const uchar *r0 = r[0], *r1 = r[1], *r2 = r[2], *r3 = r[3], *r4 = r[4];
  // Two loops: few enough pointers for the compiler to vectorise.
  for (int x = 0; x < W; ++x) a[x] = static_cast<uint16_t>(r1[x] + r2[x] + r3[x]);
  for (int x = 0; x < W; ++x) b[x] = static_cast<uint16_t>(a[x] + r0[x] + r4[x]);
  a[-2] = a[-1] = a[0];
  b[-2] = b[-1] = b[0];
  a[W] = a[W + 1] = a[W - 1];
  b[W] = b[W + 1] = b[W - 1];
  for (int x = 0; x < W; ++x) {
    const float d = static_cast<float>(a[x - 1] + a[x] + a[x + 1]) * (1.f / 9.f) -
                    static_cast<float>(b[x - 2] + b[x - 1] + b[x] + b[x + 1] + b[x + 2]) * (1.f / 25.f);
    out[x] = d * d;
  }
}

#if defined(__SSE2__)
// 16 samples to bytes: each min(v, 255) truncated, negatives to 0 (the
// scalar clamp-then-truncate).
inline __m128i pack_u8(const __m128* v) {
  const __m128 top = _mm_set1_ps(255.f);
  auto t = [&](int k) { return _mm_cvttps_epi32(_mm_min_ps(v[k], top)); };
  return _mm_packus_epi16(_mm_packs_epi32(t(0), t(1)), _mm_packs_epi32(t(2), t(3)));
}
#endif

inline uchar to_u8(float v) {
  v = v < 0.f ? 0.f : v;
  v = v > 255.f ? 255.f : v;
  return static_cast<uchar>(static_cast<int>(v));
}

// The plain inversion of n interleaved samples: dst = g src - b.
void plain_pass(const uchar* src, const float* cg, const float* cb, int n, uchar* dst) {
  int i = 0;
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  for (; i + 16 <= n; i += 16) {
    const __m128i px = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + i));
    __m128 v[4];
    for (int h = 0; h < 2; ++h) {
      const __m128i p16 = h == 0 ? _mm_unpacklo_epi8(px, zero) : _mm_unpackhi_epi8(px, zero);
      for (int q = 0; q < 2; ++q) {
        const int k = i + 8 * h + 4 * q;
        const __m128 s = _mm_cvtepi32_ps(q == 0 ? _mm_unpacklo_epi16(p16, zero) : _mm_unpackhi_epi16(p16, zero));
        v[2 * h + q] = _mm_sub_ps(_mm_mul_ps(_mm_loadu_ps(cg + k), s), _mm_loadu_ps(cb + k));
      }
    }
    _mm_storeu_si128(reinterpret_cast<__m128i*>(dst + i), pack_u8(v));
  }
#endif
  for (; i < n; ++i) dst[i] = to_u8(cg[i] * static_cast<float>(src[i]) - cb[i]);
}

// The denoised inversion of n interleaved samples (3 channels):
//     dst = g (m5 + w2 (m3 - m5) + w1 (src - m3)) - b,
// m3 = (v3[i - 3] + v3[i] + v3[i + 3]) / 9 and m5 the same over five
// columns of v5 (v3, v5: vertical sums of 3 and 5 rows, padded by 3 and 6
// samples each side). The sums are exact in 16 bits (25 * 255 < 65536).
void band_pass(const uint16_t* v3, const uint16_t* v5, const uchar* src, const float* cg, const float* cb,
               const float* w1, const float* w2, int n, uchar* dst) {
  int i = 0;
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  const __m128 k9 = _mm_set1_ps(1.f / 9.f), k25 = _mm_set1_ps(1.f / 25.f);
  auto ld = [](const uint16_t* p) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p)); };
  for (; i + 16 <= n; i += 16) {
    const __m128i px = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + i));
    __m128 v[4];
    for (int h = 0; h < 2; ++h) {
      const int j = i + 8 * h;
      const __m128i s3 = _mm_add_epi16(_mm_add_epi16(ld(v3 + j - 3), ld(v3 + j)), ld(v3 + j + 3));
      const __m128i s5 = _mm_add_epi16(
          _mm_add_epi16(_mm_add_epi16(ld(v5 + j - 6), ld(v5 + j - 3)), _mm_add_epi16(ld(v5 + j), ld(v5 + j + 3))),
          ld(v5 + j + 6));
      const __m128i p16 = h == 0 ? _mm_unpacklo_epi8(px, zero) : _mm_unpackhi_epi8(px, zero);
      for (int q = 0; q < 2; ++q) {
        const int k = j + 4 * q;
        auto widen = [&](__m128i a) {
          return _mm_cvtepi32_ps(q == 0 ? _mm_unpacklo_epi16(a, zero) : _mm_unpackhi_epi16(a, zero));
        };
        const __m128 m3 = _mm_mul_ps(widen(s3), k9), m5 = _mm_mul_ps(widen(s5), k25);
        __m128 t = _mm_add_ps(m5, _mm_mul_ps(_mm_loadu_ps(w2 + k), _mm_sub_ps(m3, m5)));
        t = _mm_add_ps(t, _mm_mul_ps(_mm_loadu_ps(w1 + k), _mm_sub_ps(widen(p16), m3)));
        v[2 * h + q] = _mm_sub_ps(_mm_mul_ps(_mm_loadu_ps(cg + k), t), _mm_loadu_ps(cb + k));
      }
    }
    _mm_storeu_si128(reinterpret_cast<__m128i*>(dst + i), pack_u8(v));
  }
#endif
  for (; i < n; ++i) {
    const float m3 = static_cast<float>(v3[i - 3] + v3[i] + v3[i + 3]) * (1.f / 9.f);
    const float m5 = static_cast<float>(v5[i - 6] + v5[i - 3] + v5[i] + v5[i + 3] + v5[i + 6]) * (1.f / 25.f);
    dst[i] = to_u8(cg[i] * (m5 + w2[i] * (m3 - m5) + w1[i] * (static_cast<float>(src[i]) - m3)) - cb[i]);
  }
}

// BT.601 luma weights (cv::COLOR_BGR2GRAY) per BGR plane.
constexpr double kLuma[3] = {0.114, 0.587, 0.299};

// One row of the tracker's grey image: t[x] = sum_c ct[4x + c] dst[3x + c]
// + ct[4x + 3] (the rounding).
void track_row(const uchar* dst, const float* ct, int W, uchar* t) {
  for (int x = 0; x < W; ++x) {
    const float* w = ct + 4 * x;
    const uchar* d = dst + 3 * x;
    t[x] = to_u8(w[0] * d[0] + w[1] * d[1] + w[2] * d[2] + w[3]);
  }
}

}  // namespace

PhysicalEnhancer::PhysicalEnhancer(const EnhanceOptions& o)
    : o_(o), snr_blend_(TrackSnrOptions{o.track_snr, o.track_snr_smoothing, o.track_snr_gain}) {
  o_.check();
}

void PhysicalEnhancer::rebuild_lut(double zmax_m) {
  const int n = 1024;
  lut_.resize(n);
  const double step = zmax_m / (n - 1);
  lut_inv_step_ = static_cast<float>(1.0 / step);
  for (int k = 0; k < n; ++k) {
    double z = k * step;
    for (int c = 0; c < 3; ++c) {  // c = BGR plane
      int r = 2 - c;
      const double B = est_.B_inf[r] * (1 - std::exp(-est_.beta[r] * z));
      const Inversion v = inversion_at(direct_transmission(est_, r, z), B, est_.prior_mean[r], o_);
      // Blended towards the identity by the water weight (no water found: 0).
      const double w = est_.water_weight, wb = 1 + w * (est_.wb_gain[r] - 1);
      const double g = wb * (1 + w * (v.gain - 1));
      lut_[k].g[c] = static_cast<float>(g);
      lut_[k].b[c] = static_cast<float>(255.0 * wb * w * v.offset) - 0.5f;  // + 0.5: round on truncation
    }
    lut_[k].b[3] = 0.f;
    // The tracker's channel weights: each channel's gain capped at the noise
    // gain allowed (the restored value scaled down where it is above).
    const double cap = o_.track_noise_gain;
    for (int c = 0; c < 3; ++c)
      lut_[k].t[c] = static_cast<float>(kLuma[c] * std::min(1.0, cap / std::max(1e-6, double(lut_[k].g[c]))));
    lut_[k].t[3] = 0.5f;  // round on truncation
    // 1 / luma noise gain^2 for equal noise in the channels:
    // sum k_c^2 / sum k_c^2 g_c^2 (k: luma weights).
    double num = 0, den = 0;
    for (int c = 0; c < 3; ++c) {
      num += kLuma[c] * kLuma[c];
      den += kLuma[c] * kLuma[c] * lut_[k].g[c] * lut_[k].g[c];
    }
    lut_[k].g[3] = static_cast<float>(std::min(1.0, num / std::max(den, 1e-12)));
  }
}

cv::Mat PhysicalEnhancer::cell_gains(const cv::Mat& block_depth, int block_px) const {
  static_assert(kSnrCellPx % 8 == 0, "a cell spans whole depth blocks");
  const int per = kSnrCellPx / block_px;
  const int gw = (block_depth.cols + per - 1) / per, gh = (block_depth.rows + per - 1) / per;
  cv::Mat z, g(gh, gw, CV_32F);
  cv::resize(block_depth, z, g.size(), 0, 0, cv::INTER_AREA);
  const int nlut = static_cast<int>(lut_.size());
  for (int i = 0; i < static_cast<int>(g.total()); ++i) {
    const int k = std::min(nlut - 1, static_cast<int>(z.ptr<float>()[i] * lut_inv_step_ + 0.5f));
    g.ptr<float>()[i] = 1.f / std::sqrt(lut_[k].g[3]);
  }
  return g;
}

void PhysicalEnhancer::set_known_water(const WaterEstimate& w) {
  if (!w.valid || !(w.median_depth_m > 0)) throw Error("enhance physical: a known water needs valid=true and median_depth_m > 0");
  est_ = w;
  est_.water_weight = 1;  // a known water is restored in full
  for (int c = 0; c < 3; ++c)
    if (!(est_.beta_D[c] > 0)) est_.beta_D[c] = est_.beta[c];
  known_ = true;
  rebuild_lut(std::max(1.0, 4.0 * est_.median_depth_m));
}

cv::Mat PhysicalEnhancer::enhance(const cv::Mat& bgr, const cv::Mat& depth_m) {
  check_enhance_input(bgr, depth_m, true, "enhance physical");
  const bool estimate_now = frames_since_ < 0 || frames_since_ + 1 >= o_.estimate_every;
  const bool snr_track = o_.track_snr > 0;
  if (o_.denoise > 0 || snr_track) {
    cv::cvtColor(bgr, luma_, cv::COLOR_BGR2GRAY);
    if (estimate_now) {
      const NoiseModel n = estimate_noise(luma_, NoiseEstimateOptions{o_.estimate_stride, 40});
      if (n.valid && !noise_.valid) {
        noise_ = n;
      } else if (n.valid) {
        noise_.a[0] = (1 - o_.smoothing) * noise_.a[0] + o_.smoothing * n.a[0];
        noise_.b[0] = (1 - o_.smoothing) * noise_.b[0] + o_.smoothing * n.b[0];
      }
    }
  }
  if (known_) {
    frames_since_ = estimate_now ? 0 : frames_since_ + 1;
  } else if (estimate_now) {
    WaterEstimate e = estimate_water(bgr, depth_m, o_, &pool_);
    if (e.valid) {
      if (!est_.valid) {
        est_ = e;
      } else {
        const double a = o_.smoothing;
        for (int c = 0; c < 3; ++c) {
          est_.beta[c] = std::exp((1 - a) * std::log(est_.beta[c]) + a * std::log(e.beta[c]));
          est_.beta_D[c] = std::exp((1 - a) * std::log(est_.beta_D[c]) + a * std::log(e.beta_D[c]));
          est_.beta_greyworld[c] = e.beta_greyworld[c];
          est_.B_inf[c] = (1 - a) * est_.B_inf[c] + a * e.B_inf[c];
          est_.wb_gain[c] = (1 - a) * est_.wb_gain[c] + a * e.wb_gain[c];
          est_.prior_mean[c] = (1 - a) * est_.prior_mean[c] + a * e.prior_mean[c];
        }
        est_.median_depth_m = (1 - a) * est_.median_depth_m + a * e.median_depth_m;
        est_.strength = water_strength(est_);
        for (int c = 0; c < 3; ++c) est_.evidence[c] = (1 - a) * est_.evidence[c] + a * e.evidence[c];
        est_.water_weight = water_weight(est_, o_);
        if (!est_.fs_bounded) est_.fs_G = o_.forward_scatter * std::min({est_.beta_D[0], est_.beta_D[1], est_.beta_D[2]});
      }
      // Depths beyond 4x the median are rare; they clamp to the last entry.
      rebuild_lut(std::max(1.0, 4.0 * est_.median_depth_m));
      frames_since_ = 0;
    } else if (frames_since_ >= 0) {
      ++frames_since_;
    }
  } else {
    ++frames_since_;
  }
  // No water found: the input itself (the denoise would still touch it).
  track_gray_.release();
  if (!est_.valid || est_.water_weight <= 0) return bgr.clone();

  // Block means of valid depth (read on a 2-pixel lattice: 16 samples per
  // 8x8 block), holes filled by push-pull at block level.
  const int bsz = 8, W = bgr.cols, H = bgr.rows;
  const int gw = (W + bsz - 1) / bsz, gh = (H + bsz - 1) / bsz;
  cv::Mat gsum(gh, gw, CV_32F, cv::Scalar(0)), gcnt(gh, gw, CV_32F, cv::Scalar(0));
  for (int y = 0; y < H; y += 2) {
    const float* d = depth_m.ptr<float>(y);
    float* s = gsum.ptr<float>(y / bsz);
    float* n = gcnt.ptr<float>(y / bsz);
    for (int x = 0; x < W; x += 2)
      if (depth_valid(d[x])) {
        s[x / bsz] += d[x];
        n[x / bsz] += 1.f;
      }
  }
  cv::Mat grid(gh, gw, CV_32F);
  for (int y = 0; y < gh; ++y)
    for (int x = 0; x < gw; ++x) {
      float n = gcnt.at<float>(y, x);
      grid.at<float>(y, x) = n > 0 ? gsum.at<float>(y, x) / n : std::numeric_limits<float>::quiet_NaN();
    }
  // Holes take a smooth fill: push-pull, then relaxed towards the harmonic
  // interpolation of the valid blocks around them (Gauss-Seidel sweeps over
  // the hole blocks only), then read bilinearly per pixel, so that no block
  // edge appears in a region without depth (the gain follows the fill).
  {
    const cv::Mat hole = gcnt == 0;
    grid = fill_invalid_depth(grid, static_cast<float>(est_.median_depth_m));
    if (cv::countNonZero(hole) > 0)
      for (int it = 0; it < 40; ++it)
        for (int y = 0; y < gh; ++y) {
          const uchar* h = hole.ptr<uchar>(y);
          float* g = grid.ptr<float>(y);
          const float* up = grid.ptr<float>(std::max(0, y - 1));
          const float* dn = grid.ptr<float>(std::min(gh - 1, y + 1));
          for (int x = 0; x < gw; ++x)
            if (h[x]) g[x] = 0.25f * (up[x] + dn[x] + g[std::max(0, x - 1)] + g[std::min(gw - 1, x + 1)]);
        }
  }

  // One pass, row by row (the rule is in physical_enhancer.h). The 3x3 and
  // 5x5 means (replicated border) come from vertical sums of three and five
  // rows; the band weights from running 7-row sums of luma and luma^2 and a
  // ring of 7 squared coarse-band luma rows, on the even rows and columns.
  cv::Mat out(bgr.size(), CV_8UC3);
  const int nlut = static_cast<int>(lut_.size());
  const Entry* lut = lut_.data();
  const float inv = lut_inv_step_;
  const int W3 = 3 * W, R = kVarRadius;
  const bool on = o_.denoise > 0 && noise_.valid;
  kidx_.resize(2 * W);
  // The horizontal bilinear weights of the fill: the same on every row, and
  // for every frame of this width.
  if (static_cast<int>(fill_x0_.size()) != W) {
    fill_x0_.resize(W);
    fill_ax_.resize(W);
    for (int xx = 0; xx < W; ++xx) {
      const float gx = std::clamp((xx + 0.5f) / bsz - 0.5f, 0.f, static_cast<float>(gw - 1));
      fill_x0_[xx] = static_cast<int>(gx);
      fill_ax_[xx] = gx - fill_x0_[xx];
    }
  }
  v3_.resize(W3 + 6);
  v5_.resize(W3 + 12);
  const int Wh = (W + 1) / 2;
  // Each per-sample row has a spare float after it (the 4-float copies of
  // the gather) or three (spread6 of an odd width).
  coef_.resize(4 * W3 + 4 * W + 8 + 3 * Wh);
  float* cg = coef_.data();   // per sample: gain
  float* cb = cg + W3 + 1;    // per sample: backscatter times gain, - 0.5
  float* w1e = cb + W3 + 1;   // per sample: weight of I - mean3
  float* w2e = w1e + W3 + 3;  // per sample: weight of mean3 - mean5
  float* ig2h = w2e + W3 + 3; // per even pixel: 1 / luma noise gain^2
  float* w1 = ig2h + Wh;      // per even pixel
  float* w2 = w1 + Wh;        // per even pixel
  float* ct = w2 + Wh;        // per pixel: the tracker's three weights and the rounding
  const bool track = o_.track_noise_gain > 0;
  if (track) track_gray_ = cv::Mat(bgr.size(), CV_8UC1);  // a new buffer: the last frame's may still be in use
  // Coarse-band energy: squared band rows y - R .. y + R in a ring of
  // 2R + 1 rows, their vertical sum, and the window sums per even pixel.
  const int ring_n = 2 * R + 1;
  band_.resize(ring_n * W + (W + 2 * R) + Wh);
  float* ring = band_.data();
  float* e2v = ring + ring_n * W + R;  // vertical sum, padded by R
  float* e2h = e2v + W + R;            // per even pixel: window mean of the squared band
  bsum_.resize(2 * (W + 4));
  uint16_t* bs3 = bsum_.data();        // scratch rows of coarse_energy_row
  uint16_t* bs5 = bs3 + W + 4;
  int next_band_row = -R;                       // next row of the ring to fill
  auto slot = [&](int yy) { return ring + ((yy % ring_n + ring_n) % ring_n) * W; };
  hsum_.resize(2 * Wh);
  int32_t* hs = hsum_.data();   // per even pixel: window sum of luma
  int32_t* hss = hs + Wh;       // per even pixel: window sum of luma^2
  sy_.assign(W + 2 * R, 0);
  syy_.assign(W + 2 * R, 0);
  int32_t* sy = sy_.data() + R;
  int32_t* syy = syy_.data() + R;
  auto row = [&](int yy) { return luma_.ptr<uchar>(std::clamp(yy, 0, H - 1)); };
  if (on)
    for (int yy = -R; yy <= R; ++yy) accumulate_row<true>(row(yy), W, sy, syy);
  const float na = static_cast<float>(noise_.a[0]), nb = static_cast<float>(noise_.b[0]);
  const float floor_k = 1.f - static_cast<float>(o_.denoise);
  const float mg1 = static_cast<float>(o_.denoise_margin) - 1.f, mg2 = static_cast<float>(o_.denoise_margin_coarse) - 1.f;
  const float n1 = 8.f / 9.f, n2 = 16.f / 225.f, inv_area = 1.f / ((2 * R + 1) * (2 * R + 1));
  for (int y = 0; y < H; ++y) {
    const float* d = depth_m.ptr<float>(y);
    const uchar* src = bgr.ptr<uchar>(y);
    uchar* dst = out.ptr<uchar>(y);
    // The fill's depth for this row, bilinear between block centres.
    const float gy = std::clamp((y + 0.5f) / bsz - 0.5f, 0.f, static_cast<float>(gh - 1));
    const int gy0 = static_cast<int>(gy), gy1 = std::min(gh - 1, gy0 + 1);
    const float ay = gy - gy0;
    const float* g0 = grid.ptr<float>(gy0);
    const float* g1 = grid.ptr<float>(gy1);
    // LUT index per pixel: its depth, or for a hole the fill's (branch-free).
    int* kidx = kidx_.data();
    int* kfill = kidx + W;
    bool any_hole = false;
    for (int xx = 0; xx < W; ++xx) any_hole |= !depth_valid(d[xx]);
    if (any_hole)
      for (int xx = 0; xx < W; ++xx) {
        const int a = fill_x0_[xx], b = std::min(gw - 1, a + 1);
        const float ax = fill_ax_[xx];
        const float z = (1 - ay) * (g0[a] + ax * (g0[b] - g0[a])) + ay * (g1[a] + ax * (g1[b] - g1[a]));
        kfill[xx] = std::min(nlut - 1, static_cast<int>(z * inv + 0.5f));
      }
    int x = 0;
#if defined(__SSE2__)
    {
      const __m128 zero = _mm_setzero_ps();
      const __m128 big = _mm_set1_ps(1e30f), vinv = _mm_set1_ps(inv), half = _mm_set1_ps(0.5f),
                   last = _mm_set1_ps(static_cast<float>(nlut - 1));
      for (; x + 4 <= W; x += 4) {
        const __m128 z = _mm_loadu_ps(d + x);
        const __m128i valid = _mm_castps_si128(_mm_and_ps(_mm_cmpgt_ps(z, zero), _mm_cmplt_ps(z, big)));
        // min in float before truncation: the same index as after it.
        const __m128i k = _mm_cvttps_epi32(_mm_min_ps(_mm_add_ps(_mm_mul_ps(z, vinv), half), last));
        const __m128i fb = _mm_loadu_si128(reinterpret_cast<const __m128i*>(kfill + x));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(kidx + x),
                         _mm_or_si128(_mm_and_si128(valid, k), _mm_andnot_si128(valid, fb)));
      }
    }
#endif
    for (; x < W; ++x) {
      const float z = d[x];
      kidx[x] = depth_valid(z) ? std::min(nlut - 1, static_cast<int>(z * inv + 0.5f)) : kfill[x];
    }
    // Gather the coefficients per pixel: one 4-float copy each for gain and
    // offset (the fourth float is overwritten by the next pixel).
    for (x = 0; x < W; ++x) {
      const Entry& e = lut[kidx[x]];
#if defined(__SSE2__)
      _mm_storeu_ps(cg + 3 * x, _mm_loadu_ps(e.g));
      _mm_storeu_ps(cb + 3 * x, _mm_loadu_ps(e.b));
      if (track) _mm_storeu_ps(ct + 4 * x, _mm_loadu_ps(e.t));
#else
      for (int c = 0; c < 3; ++c) {
        cg[3 * x + c] = e.g[c];
        cb[3 * x + c] = e.b[c];
      }
      if (track) std::copy(e.t, e.t + 4, ct + 4 * x);
#endif
    }
    if (!on) {
      plain_pass(src, cg, cb, W3, dst);
      if (track) track_row(dst, ct, W, track_gray_.ptr<uchar>(y));
      continue;
    }
    const uchar* up2 = bgr.ptr<uchar>(std::max(0, y - 2));
    const uchar* up = bgr.ptr<uchar>(std::max(0, y - 1));
    const uchar* dn = bgr.ptr<uchar>(std::min(H - 1, y + 1));
    const uchar* dn2 = bgr.ptr<uchar>(std::min(H - 1, y + 2));
    uint16_t* v3 = v3_.data() + 3;
    uint16_t* v5 = v5_.data() + 6;
    for (int i = 0; i < W3; ++i) v3[i] = static_cast<uint16_t>(up[i] + src[i] + dn[i]);
    for (int i = 0; i < W3; ++i) v5[i] = static_cast<uint16_t>(v3[i] + up2[i] + dn2[i]);
    for (int c = 0; c < 3; ++c) {
      v3[c - 3] = v3[c];
      v3[W3 + c] = v3[W3 - 3 + c];
      v5[c - 6] = v5[c - 3] = v5[c];
      v5[W3 + c] = v5[W3 + 3 + c] = v5[W3 - 3 + c];
    }
    // Band weights from the local luma variance, on the even rows and
    // columns (the 7x7 window statistics change slowly; each value serves a
    // 2x2 block): window sums of rows y - R .. y + R are kept up to date.
    if ((y & 1) == 0) {
      if (y > 0) {
        accumulate_row<true>(row(y + R - 1), W, sy, syy);
        accumulate_row<true>(row(y + R), W, sy, syy);
      }
      for (int c = 1; c <= R; ++c) {
        sy[-c] = sy[0];
        syy[-c] = syy[0];
        sy[W - 1 + c] = sy[W - 1];
        syy[W - 1 + c] = syy[W - 1];
      }
      for (; next_band_row <= y + R; ++next_band_row) {
        const uchar* r5[5];
        for (int k = 0; k < 5; ++k) r5[k] = row(std::clamp(next_band_row, 0, H - 1) + k - 2);
        coarse_energy_row(r5, W, bs3, bs5, slot(next_band_row));
      }
      {
        static_assert(kVarRadius == 3, "the vertical sum below spells out 7 rows");
        const float *r0 = slot(y - 3), *r1 = slot(y - 2), *r2 = slot(y - 1), *r3 = slot(y), *r4 = slot(y + 1),
                    *r5 = slot(y + 2), *r6 = slot(y + 3);
        for (int x2 = 0; x2 < W; ++x2) e2v[x2] = r0[x2] + r1[x2] + r2[x2] + r3[x2] + r4[x2] + r5[x2] + r6[x2];
        for (int c = 1; c <= R; ++c) {
          e2v[-c] = e2v[0];
          e2v[W - 1 + c] = e2v[W - 1];
        }
      }
      // Horizontal window sums (an integer loop, then a float loop; both vectorise).
      for (int j = 0; j < Wh; ++j) {
        const int x2 = 2 * j;
        int32_t ay = 0, ayy = 0;
        for (int k = -R; k <= R; ++k) {
          ay += sy[x2 + k];
          ayy += syy[x2 + k];
        }
        float e = 0.f;
        for (int k = -R; k <= R; ++k) e += e2v[x2 + k];
        hs[j] = ay;
        hss[j] = ayy;
        e2h[j] = e * inv_area;
        ig2h[j] = lut[kidx[x2]].g[3];
      }
      for (int j = 0; j < Wh; ++j) {
        const float hy = static_cast<float>(hs[j]) * inv_area, hyy = static_cast<float>(hss[j]) * inv_area;
        const float var = hyy - hy * hy, noise = na * hy + nb, q = ig2h[j], rise = 1.f - q;
        float S1 = var - (1.f + mg1 * rise) * noise, S2 = e2h[j] - (1.f + mg2 * rise) * n2 * noise;
        S1 = S1 > 0.f ? S1 : 0.f;
        S2 = S2 > 0.f ? S2 : 0.f;
        const float f = floor_k * q;
        const float a1 = std::sqrt((S1 + n1 * noise * f) / (S1 + n1 * noise + 1e-9f));
        const float a2 = std::sqrt((S2 + n2 * noise * f) / (S2 + n2 * noise + 1e-9f));
        w1[j] = a1 < 1.f ? a1 : 1.f;
        w2[j] = a2 < 1.f ? a2 : 1.f;
      }
      accumulate_row<false>(row(y - R), W, sy, syy);
      accumulate_row<false>(row(y - R + 1), W, sy, syy);
      spread6(w1, Wh, w1e);
      spread6(w2, Wh, w2e);
    }
    band_pass(v3, v5, src, cg, cb, w1e, w2e, W3, dst);
    if (track) track_row(dst, ct, W, track_gray_.ptr<uchar>(y));
  }
  if (snr_track && noise_.valid) track_gray_ = snr_blend_.make(luma_, out, noise_, cell_gains(grid, bsz));
  return out;
}

}  // namespace seamesh
