#include "seamesh/water/physical_enhancer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"
#include "seamesh/water/depth_fill.h"

namespace seamesh {
namespace {

struct Fit {
  double beta = 0, A = 0, sse = std::numeric_limits<double>::infinity();
};

// y = A + C e^{-b z} with 0 <= A <= 1 and 0 <= J_dark = A + C <= 1, for a fixed b.
Fit fit_fixed_beta(const std::vector<double>& z, const std::vector<double>& y, double b) {
  const size_t n = z.size();
  std::vector<double> e(n);
  for (size_t i = 0; i < n; ++i) e[i] = std::exp(-b * z[i]);
  auto sse_of = [&](double A, double C) {
    double s = 0;
    for (size_t i = 0; i < n; ++i) {
      double r = y[i] - A - C * e[i];
      s += r * r;
    }
    return s;
  };
  Fit best;
  best.beta = b;
  auto consider = [&](double A, double C) {
    A = std::clamp(A, 0.0, 1.0);
    C = std::clamp(C, -A, 1.0 - A);
    double s = sse_of(A, C);
    if (s < best.sse) {
      best.sse = s;
      best.A = A;
    }
  };
  // Unconstrained least squares in (A, C).
  double se = 0, see = 0, sy = 0, sey = 0;
  for (size_t i = 0; i < n; ++i) {
    se += e[i];
    see += e[i] * e[i];
    sy += y[i];
    sey += e[i] * y[i];
  }
  double det = n * see - se * se;
  if (std::abs(det) > 1e-12) {
    double A = (see * sy - se * sey) / det, C = (n * sey - se * sy) / det;
    if (A >= 0 && A <= 1 && C <= 1 - A && C >= -A) {
      best.sse = sse_of(A, C);
      best.A = A;
      best.beta = b;
      return best;
    }
  }
  // Boundaries: J_dark = 0 (C = -A), A = 0, A = 1, J_dark = 1.
  consider(sy / n, 0.0);
  if (see > 1e-12) consider(0.0, sey / see);
  double su = 0, suu = 0, suy = 0;
  for (size_t i = 0; i < n; ++i) {
    double u = 1 - e[i];
    su += u;
    suu += u * u;
    suy += u * y[i];
  }
  if (suu > 1e-12) consider(suy / suu, -suy / suu);
  if (see > 1e-12) consider(1.0, (sey - se) / see);
  // J_dark = 1: y - e = A (1 - e).
  double sue = 0;
  for (size_t i = 0; i < n; ++i) sue += (1 - e[i]) * (y[i] - e[i]);
  if (suu > 1e-12) consider(sue / suu, 1.0 - sue / suu);
  return best;
}

}  // namespace

WaterEstimate estimate_water(const cv::Mat& bgr, const cv::Mat& depth_m, const EnhanceOptions& o, WaterPool* pool) {
  WaterEstimate est;
  const int s = o.estimate_stride;
  std::vector<float> zs;
  std::vector<cv::Vec3b> cs;
  zs.reserve((bgr.rows / s + 1) * (bgr.cols / s + 1));
  cs.reserve(zs.capacity());
  for (int y = s / 2; y < bgr.rows; y += s) {
    const float* d = depth_m.ptr<float>(y);
    const cv::Vec3b* c = bgr.ptr<cv::Vec3b>(y);
    for (int x = s / 2; x < bgr.cols; x += s)
      if (depth_valid(d[x])) {
        zs.push_back(d[x]);
        cs.push_back(c[x]);
      }
  }
  if (zs.size() < 100) return est;
  std::vector<float> sorted = zs;
  auto q = [&](double f) {
    size_t k = static_cast<size_t>(f * (sorted.size() - 1));
    std::nth_element(sorted.begin(), sorted.begin() + k, sorted.end());
    return static_cast<double>(sorted[k]);
  };
  const double zlo = q(0.02), zhi = q(0.98);
  est.median_depth_m = q(0.5);
  const int nb = o.depth_bins;
  const double width = std::max(1e-3, (zhi - zlo) / nb);
  std::vector<std::vector<int>> bins(nb);
  for (size_t i = 0; i < zs.size(); ++i) {
    if (zs[i] < zlo || zs[i] > zhi) continue;
    int b = std::min(nb - 1, static_cast<int>((zs[i] - zlo) / width));
    bins[b].push_back(static_cast<int>(i));
  }
  // Per bin: mean depth, pixel count, and per channel the dark quantile and
  // the mean (0..1).
  std::vector<double> bz, bw;
  std::array<std::vector<double>, 3> by, bm;  // RGB
  const size_t min_count = std::max<size_t>(10, zs.size() / (nb * 20));
  std::vector<uchar> v;
  for (const auto& b : bins) {
    if (b.size() < min_count) continue;
    double zsum = 0;
    for (int i : b) zsum += zs[i];
    bz.push_back(zsum / b.size());
    bw.push_back(static_cast<double>(b.size()));
    for (int c = 0; c < 3; ++c) {
      v.clear();
      double sum = 0;
      for (int i : b) {
        v.push_back(cs[i][2 - c]);
        sum += cs[i][2 - c];
      }
      bm[c].push_back(sum / (255.0 * b.size()));
      size_t k = static_cast<size_t>(o.dark_quantile * (v.size() - 1));
      std::nth_element(v.begin(), v.begin() + k, v.end());
      by[c].push_back(v[k] / 255.0);
    }
  }
  if (bz.size() < 3) return est;
  // Veiling-light anchor: the colour of the farthest 2 % of samples, which
  // at range is mostly backscatter.
  std::array<double, 3> A_far{0, 0, 0};
  {
    std::array<std::vector<uchar>, 3> far;
    for (size_t i = 0; i < zs.size(); ++i)
      if (zs[i] >= zhi)
        for (int c = 0; c < 3; ++c) far[c].push_back(cs[i][2 - c]);
    for (int c = 0; c < 3; ++c) {
      auto& v = far[c];
      if (v.empty()) continue;
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      A_far[c] = v[v.size() / 2] / 255.0;
    }
  }
  if (pool) {
    std::vector<WaterPool::Bin> mine(bz.size());
    for (size_t k = 0; k < bz.size(); ++k) {
      mine[k].z = bz[k];
      mine[k].count = bw[k];
      for (int c = 0; c < 3; ++c) {
        mine[k].dark[c] = by[c][k];
        mine[k].mean[c] = bm[c][k];
      }
    }
    pool->frames.push_back(mine);
    pool->far_colour.push_back(A_far);
    while (static_cast<int>(pool->frames.size()) > o.pool_frames) {
      pool->frames.pop_front();
      pool->far_colour.pop_front();
    }
    bz.clear();
    bw.clear();
    for (int c = 0; c < 3; ++c) {
      by[c].clear();
      bm[c].clear();
      A_far[c] = 0;
    }
    for (const auto& f : pool->frames)
      for (const auto& b : f) {
        bz.push_back(b.z);
        bw.push_back(b.count);
        for (int c = 0; c < 3; ++c) {
          by[c].push_back(b.dark[c]);
          bm[c].push_back(b.mean[c]);
        }
      }
    for (const auto& fc : pool->far_colour)
      for (int c = 0; c < 3; ++c) A_far[c] += fc[c] / pool->far_colour.size();
  }
  double sw = 0, swz = 0, swzz = 0;
  for (size_t k = 0; k < bz.size(); ++k) {
    sw += bw[k];
    swz += bw[k] * bz[k];
    swzz += bw[k] * bz[k] * bz[k];
  }
  const double zvar = swzz / sw - (swz / sw) * (swz / sw);
  // beta_D for a backscatter hypothesis: with the backscatter removed, the
  // mean of each bin falls as E[J_c] exp(-beta_D z) when reflectance does not
  // depend on range (grey world per depth bin): beta_D is minus the
  // count-weighted slope of log(mean) over the bin depths.
  auto beta_d_of = [&](int c, double A, double b) {
    if (zvar < 1e-9) return b;
    double swl = 0, swzl = 0;
    for (size_t k = 0; k < bz.size(); ++k) {
      double l = std::log(std::max(1.0 / 255.0, bm[c][k] - A * (1 - std::exp(-b * bz[k]))));
      swl += bw[k] * l;
      swzl += bw[k] * bz[k] * l;
    }
    double slope = (swzl / sw - (swz / sw) * (swl / sw)) / zvar;
    return std::clamp(-slope, o.beta_min, o.beta_max);
  };
  // Backscatter fit with beta on a log grid. Dark samples alone often leave
  // beta undetermined (backscatter saturates within a few metres), so the
  // score adds two soft priors: that the grey-world attenuation agrees, and
  // that B_inf is near the colour of the farthest samples (sd 0.05):
  // SSE / best SSE + 2 (ln(beta_D / beta))^2 + ((B_inf - far) / 0.05)^2.
  // Where the dark samples are decisive the SSE term dominates. The chosen
  // beta is used for the attenuation too: on real scenes reflectance does
  // depend on range (near desks, far walls), which biases beta_D itself.
  const int ngrid = 96;
  const double sse_floor = bz.size() * std::pow(1.0 / 255.0, 2);
  for (int c = 0; c < 3; ++c) {
    std::vector<Fit> fits(ngrid);
    double best_sse = std::numeric_limits<double>::infinity();
    for (int g = 0; g < ngrid; ++g) {
      double b = o.beta_min * std::pow(o.beta_max / o.beta_min, g / double(ngrid - 1));
      fits[g] = fit_fixed_beta(bz, by[c], b);
      best_sse = std::min(best_sse, fits[g].sse);
    }
    double best_score = std::numeric_limits<double>::infinity();
    for (const Fit& f : fits) {
      double bd = beta_d_of(c, f.A, f.beta);
      double score = f.sse / std::max(best_sse, sse_floor) + 2.0 * std::pow(std::log(bd / f.beta), 2) +
                     std::pow((f.A - A_far[c]) / 0.05, 2);
      if (score < best_score) {
        best_score = score;
        est.beta[c] = f.beta;
        est.B_inf[c] = f.A;
        est.beta_greyworld[c] = bd;
      }
    }
  }
  // Grey-world white balance on the restored samples.
  std::array<double, 3> mean{0, 0, 0};
  for (size_t i = 0; i < zs.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      double t = std::exp(-est.beta[c] * zs[i]);
      double J = (cs[i][2 - c] / 255.0 - est.B_inf[c] * (1 - t)) / std::max(t, o.min_transmission);
      mean[c] += std::clamp(J, 0.0, 1.0);
    }
  double m = (mean[0] + mean[1] + mean[2]) / 3.0;
  for (int c = 0; c < 3; ++c)
    est.wb_gain[c] = mean[c] > 1e-6 ? std::pow(m / mean[c], o.white_balance) : 1.0;
  est.valid = true;
  return est;
}

PhysicalEnhancer::PhysicalEnhancer(const EnhanceOptions& o) : o_(o) { o_.check(); }

void PhysicalEnhancer::rebuild_lut(double zmax_m) {
  const int n = 1024;
  lut_.resize(n);
  const double step = zmax_m / (n - 1);
  lut_inv_step_ = static_cast<float>(1.0 / step);
  for (int k = 0; k < n; ++k) {
    double z = k * step;
    for (int c = 0; c < 3; ++c) {  // c = BGR plane
      int r = 2 - c;
      double t = std::exp(-est_.beta[r] * z);
      lut_[k].b[c] = static_cast<float>(255.0 * est_.B_inf[r] * (1 - t));
      const double g = est_.wb_gain[r] / std::max(t, o_.min_transmission);
      // Wiener shrinkage of the detail (I - local mean) where the
      // transmission is low and the gain would mostly amplify noise.
      const double gd = o_.denoise > 0 ? g * t * t / (t * t + o_.denoise) : g;
      // out = (mean - b) g + (I - mean) gd = I gd + mean (g - gd) - b g
      lut_[k].gd[c] = static_cast<float>(gd);
      lut_[k].gm[c] = static_cast<float>(g - gd);
      lut_[k].b[c] = static_cast<float>(lut_[k].b[c] * g);
    }
  }
}

cv::Mat PhysicalEnhancer::enhance(const cv::Mat& bgr, const cv::Mat& depth_m) {
  check_enhance_input(bgr, depth_m, true, "enhance physical");
  if (frames_since_ < 0 || frames_since_ + 1 >= o_.estimate_every) {
    WaterEstimate e = estimate_water(bgr, depth_m, o_, &pool_);
    if (e.valid) {
      if (!est_.valid) {
        est_ = e;
      } else {
        const double a = o_.smoothing;
        for (int c = 0; c < 3; ++c) {
          est_.beta[c] = std::exp((1 - a) * std::log(est_.beta[c]) + a * std::log(e.beta[c]));
          est_.beta_greyworld[c] = e.beta_greyworld[c];
          est_.B_inf[c] = (1 - a) * est_.B_inf[c] + a * e.B_inf[c];
          est_.wb_gain[c] = (1 - a) * est_.wb_gain[c] + a * e.wb_gain[c];
        }
        est_.median_depth_m = (1 - a) * est_.median_depth_m + a * e.median_depth_m;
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
  if (!est_.valid) return bgr.clone();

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
  grid = fill_invalid_depth(grid, static_cast<float>(est_.median_depth_m));

  cv::Mat mu;
  if (o_.denoise > 0) cv::blur(bgr, mu, cv::Size(3, 3), cv::Point(-1, -1), cv::BORDER_REPLICATE);
  cv::Mat out(bgr.size(), CV_8UC3);
  const int nlut = static_cast<int>(lut_.size());
  const float inv = lut_inv_step_;
  std::vector<int> kidx(W);
  for (int y = 0; y < H; ++y) {
    const float* d = depth_m.ptr<float>(y);
    const uchar* src = bgr.ptr<uchar>(y);
    const uchar* m = o_.denoise > 0 ? mu.ptr<uchar>(y) : src;
    uchar* dst = out.ptr<uchar>(y);
    const float* g = grid.ptr<float>(y / bsz);
    // LUT index per pixel first (a branch-free loop the compiler vectorises),
    // holes patched from the block grid after.
    for (int x = 0; x < W; ++x) {
      float z = d[x];
      kidx[x] = (z > 0.f && z < 1e30f) ? std::min(nlut - 1, static_cast<int>(z * inv + 0.5f)) : -1;
    }
    for (int x = 0; x < W; ++x)
      if (kidx[x] < 0) kidx[x] = std::min(nlut - 1, static_cast<int>(g[x / bsz] * inv + 0.5f));
    for (int x = 0; x < W; ++x) {
      const Entry& e = lut_[kidx[x]];
      for (int c = 0; c < 3; ++c) {
        float v = src[3 * x + c] * e.gd[c] + m[3 * x + c] * e.gm[c] - e.b[c];
        v = std::min(255.f, std::max(0.f, v));
        dst[3 * x + c] = static_cast<uchar>(v + 0.5f);
      }
    }
  }
  return out;
}

}  // namespace seamesh
