#include "seamesh/water/water_estimation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "seamesh/water/depth_fill.h"

namespace seamesh {

BackscatterFit fit_fixed_beta(const std::vector<double>& e, const std::vector<double>& y, const std::vector<double>& w, double b) {
  const size_t n = e.size();
  auto sse_of = [&](double A, double C) {
    double s = 0;
    for (size_t i = 0; i < n; ++i) {
      double r = y[i] - A - C * e[i];
      s += w[i] * r * r;
    }
    return s;
  };
  BackscatterFit best;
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
  double sw = 0, se = 0, see = 0, sy = 0, sey = 0, su = 0, suu = 0, suy = 0, sue = 0;
  for (size_t i = 0; i < n; ++i) {
    const double u = 1 - e[i];
    sw += w[i];
    se += w[i] * e[i];
    see += w[i] * e[i] * e[i];
    sy += w[i] * y[i];
    sey += w[i] * e[i] * y[i];
    su += w[i] * u;
    suu += w[i] * u * u;
    suy += w[i] * u * y[i];
    sue += w[i] * u * (y[i] - e[i]);
  }
  if (sw <= 0) return best;
  // Unconstrained least squares in (A, C).
  double det = sw * see - se * se;
  if (std::abs(det) > 1e-12 * sw * sw) {
    double A = (see * sy - se * sey) / det, C = (sw * sey - se * sy) / det;
    if (A >= 0 && A <= 1 && C <= 1 - A && C >= -A) {
      best.sse = sse_of(A, C);
      best.A = A;
      return best;
    }
  }
  // Boundaries: C = 0, A = 0, J_dark = 0 (C = -A), A = 1, J_dark = 1.
  consider(sy / sw, 0.0);
  if (see > 1e-12) consider(0.0, sey / see);
  if (suu > 1e-12) consider(suy / suu, -suy / suu);
  if (see > 1e-12) consider(1.0, (sey - se) / see);
  if (suu > 1e-12) consider(sue / suu, 1.0 - sue / suu);
  return best;
}

BackscatterFit fit_fixed_beta_robust(const std::vector<double>& e, const std::vector<double>& y, const std::vector<double>& w0,
                          double b, double s) {
  std::vector<double> w = w0;
  BackscatterFit f;
  const size_t n = e.size();
  for (int it = 0; it < 4; ++it) {
    f = fit_fixed_beta(e, y, w, b);
    // C of the fit: recompute from A by least squares on the residual.
    double num = 0, den = 0;
    for (size_t i = 0; i < n; ++i) {
      num += w[i] * e[i] * (y[i] - f.A);
      den += w[i] * e[i] * e[i];
    }
    double C = den > 0 ? std::clamp(num / den, -f.A, 1.0 - f.A) : 0.0;
    double cost = 0;
    for (size_t i = 0; i < n; ++i) {
      double r = y[i] - f.A - C * e[i];
      double q = r / s;
      w[i] = r > 0 ? w0[i] / (1 + q * q) : w0[i];
      cost += w0[i] * (r > 0 ? s * s * std::log1p(q * q) : r * r);
    }
    f.sse = cost;
  }
  return f;
}

// The direct-signal attenuation of one channel (Sea-thru's grey world per
// depth bin): with the backscatter removed, a bin's mean falls as
// E[J] exp(-beta_D z) when reflectance does not depend on range, so beta_D is
// minus the weighted slope of ln(mean - backscatter) over the bins whose
// direct signal is measurable. Real scenes break that assumption (a near
// desk, a far wall), and few bins leave the slope loose, so the slope is
// shrunk in log space towards beta_B by its uncertainty: the prior is
// ln beta_D ~ N(ln beta_B, kPriorSd^2) (the revised model of Akkaynak and
// Treibitz: the two differ, by a factor that rarely exceeds 2), the slope's
// own variance is its standard error plus kModelSd^2 for the reflectance
// assumption. Returns beta_B when fewer than 3 bins carry direct signal.
double direct_attenuation(const std::vector<double>& z, const std::vector<double>& w, const std::vector<double>& mean,
                          double beta_B, double B_inf, const EnhanceOptions& o) {
  constexpr double kPriorSd = 0.5, kModelSd = 0.2, kMinDirect = 5.0 / 255.0;
  double sw = 0, sww = 0, swz = 0, swzz = 0, swl = 0, swzl = 0, swll = 0;
  int used = 0;
  for (size_t k = 0; k < z.size(); ++k) {
    const double D = mean[k] - B_inf * (1 - std::exp(-beta_B * z[k]));
    if (D < kMinDirect) continue;
    const double l = std::log(D);
    sw += w[k];
    sww += w[k] * w[k];
    swz += w[k] * z[k];
    swzz += w[k] * z[k] * z[k];
    swl += w[k] * l;
    swzl += w[k] * z[k] * l;
    swll += w[k] * l * l;
    ++used;
  }
  if (used < 3 || sw <= 0) return beta_B;
  const double mz = swz / sw, ml = swl / sw;
  const double zv = swzz / sw - mz * mz;
  if (zv < 1e-4) return beta_B;  // the bins span less than about a centimetre
  const double czl = swzl / sw - mz * ml, lv = std::max(0.0, swll / sw - ml * ml);
  const double slope = czl / zv;
  const double s = std::clamp(-slope, o.beta_min, o.beta_max);
  // Weighted residual variance, and the slope's variance over n_eff samples.
  const double r2 = std::max(0.0, lv - slope * czl);
  const double n_eff = sw * sw / sww;
  const double var_slope = r2 / std::max(1.0, n_eff - 2) / zv;
  const double var_log = var_slope / (s * s) + kModelSd * kModelSd, var_prior = kPriorSd * kPriorSd;
  const double lb = (std::log(s) / var_log + std::log(beta_B) / var_prior) / (1 / var_log + 1 / var_prior);
  return std::clamp(std::exp(lb), o.beta_min, o.beta_max);
}

double direct_transmission(double beta, double G, double z) {
  const double t = std::exp(-beta * z);
  return G > 0 ? t * (1 + std::max(0.0, std::exp(-G * z) - t)) : t;
}

double bounded_direct_transmission(double beta, double z) {
  const double t = std::exp(-beta * z);
  return t * std::sqrt(2 - t);
}

double gain_direct_transmission(double beta, double z, double phi) {
  const double t = std::exp(-beta * z);
  return t * std::pow(2 - t, phi);
}

double direct_transmission(const WaterEstimate& w, int c, double z) {
  return w.fs_bounded ? gain_direct_transmission(w.beta_D[c], z, w.fs_phi)
                      : direct_transmission(w.beta_D[c], w.fs_G, z);
}

Inversion inversion_at(double t, double backscatter, double mu, const EnhanceOptions& o) {
  Inversion v;
  const double t0 = o.min_transmission;
  if (o.inversion == "clamp") {
    v.gain = 1.0 / std::max(t, t0);
    v.offset = backscatter * v.gain;
  } else {
    const double k = t / (t * t + t0 * t0);
    v.gain = k;
    v.offset = k * backscatter - (1 - k * t) * mu;
  }
  return v;
}

double backscatter_evidence(const std::vector<double>& z, const std::vector<double>& dark, double beta, double B_inf) {
  if (z.size() < 3) return 0;
  const auto [zlo, zhi] = std::minmax_element(z.begin(), z.end());
  std::vector<double> e(z.size());
  double num = 0, den = 0;
  for (size_t k = 0; k < z.size(); ++k) {
    e[k] = std::exp(-beta * z[k]);
    num += e[k] * (dark[k] - B_inf);
    den += e[k] * e[k];
  }
  const double C = den > 0 ? std::clamp(num / den, -B_inf, 1.0 - B_inf) : 0.0;
  double s2 = 0;
  int n = 0;
  for (size_t k = 0; k < z.size(); ++k) {
    const double r = dark[k] - B_inf - C * e[k];
    if (r < 0) {
      s2 += r * r;
      ++n;
    }
  }
  const double scatter = std::max(1.0 / 255.0, n > 0 ? std::sqrt(s2 / n) : 0.0);
  const double rise = B_inf * (std::exp(-beta * *zlo) - std::exp(-beta * *zhi));
  return rise / scatter;
}

double water_weight(const WaterEstimate& w, const EnhanceOptions& o) {
  const double e = std::max({w.evidence[0], w.evidence[1], w.evidence[2]});
  if (o.water_evidence <= 0) return 1.0;
  return std::clamp((e - o.water_evidence) / o.water_evidence, 0.0, 1.0);
}

double water_strength(const WaterEstimate& w) {
  double t = 0;
  for (int c = 0; c < 3; ++c) t += std::exp(-w.beta[c] * w.median_depth_m) / 3.0;
  return 1.0 - t;
}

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
  // Bins where the direct signal (bin mean minus the hypothesis' backscatter)
  // is measurable: at least min_direct (5 DN); extinct bins say nothing
  // about the attenuation and would pull the slope to zero.
  const double min_direct = 5.0 / 255.0;
  // Per grid hypothesis g: exp(-beta z_k) and ln T_D(z_k), shared by the channels.
  const int ngrid = 96;
  std::vector<std::vector<double>> egrid(ngrid, std::vector<double>(bz.size())), ltgrid = egrid;
  std::vector<double> bgrid(ngrid);
  const bool fs_bounded = o.forward_scatter_rule == "bounded";
  for (int g = 0; g < ngrid; ++g) {
    bgrid[g] = o.beta_min * std::pow(o.beta_max / o.beta_min, g / double(ngrid - 1));
    for (size_t k = 0; k < bz.size(); ++k) {
      egrid[g][k] = std::exp(-bgrid[g] * bz[k]);
      ltgrid[g][k] = std::log(fs_bounded ? gain_direct_transmission(bgrid[g], bz[k], o.forward_scatter_share)
                                         : direct_transmission(bgrid[g], o.forward_scatter * bgrid[g], bz[k]));
    }
  }
  auto beta_d_of = [&](int c, double A, int g, double* eff) {
    const double b = bgrid[g];
    *eff = b;
    if (zvar < 1e-9) return b;
    double sw4 = 0, swz4 = 0, swzz4 = 0, swl = 0, swzl = 0, swt = 0, swzt = 0;
    int used = 0;
    for (size_t k = 0; k < bz.size(); ++k) {
      double D = bm[c][k] - A * (1 - egrid[g][k]);
      if (D < min_direct) continue;
      double l = std::log(D);
      double lt = ltgrid[g][k];
      const double w = bw[k], z = bz[k];
      sw4 += w;
      swz4 += w * z;
      swzz4 += w * z * z;
      swl += w * l;
      swzl += w * z * l;
      swt += w * lt;
      swzt += w * z * lt;
      ++used;
    }
    if (used < 3) return std::numeric_limits<double>::quiet_NaN();
    const double zv = swzz4 / sw4 - (swz4 / sw4) * (swz4 / sw4);
    if (zv < 1e-6) return std::numeric_limits<double>::quiet_NaN();
    double slope = (swzl / sw4 - (swz4 / sw4) * (swl / sw4)) / zv;
    *eff = -(swzt / sw4 - (swz4 / sw4) * (swt / sw4)) / zv;
    return std::clamp(-slope, o.beta_min, o.beta_max);
  };
  // Backscatter fit with beta on a log grid (robust cost of the dark
  // samples). Dark samples alone often leave beta undetermined
  // (backscatter saturates within a few metres), so the score adds two soft
  // priors: that the grey-world attenuation agrees with the slope the
  // hypothesis predicts for ln T_D over the measurable bins, and that B_inf
  // is near the colour of the farthest samples (sd 0.05):
  // cost / best cost + 2 (ln(beta_D / slope))^2 + ((B_inf - far) / 0.05)^2.
  // Where the dark samples are decisive the first term dominates. The
  // chosen beta is used for the direct signal too: on real scenes
  // reflectance does depend on range (near desks, far walls), which biases
  // beta_D itself.
  const double sse_floor = bz.size() * std::pow(1.0 / 255.0, 2);
  std::vector<double> ones(bz.size(), 1.0);
  for (int c = 0; c < 3; ++c) {
    std::vector<BackscatterFit> fits(ngrid);
    double best_sse = std::numeric_limits<double>::infinity();
    for (int g = 0; g < ngrid; ++g) {
      fits[g] = fit_fixed_beta_robust(egrid[g], by[c], ones, bgrid[g], 3.0 / 255.0);
      best_sse = std::min(best_sse, fits[g].sse);
    }
    double best_score = std::numeric_limits<double>::infinity();
    for (int g = 0; g < ngrid; ++g) {
      const BackscatterFit& f = fits[g];
      double eff = f.beta;
      double bd = beta_d_of(c, f.A, g, &eff);
      double grey = std::isfinite(bd) ? 2.0 * std::pow(std::log(bd / eff), 2) : 0.0;
      double score = f.sse / std::max(best_sse, sse_floor) + grey + std::pow((f.A - A_far[c]) / 0.05, 2);
      if (score < best_score) {
        best_score = score;
        est.beta[c] = f.beta;
        est.B_inf[c] = f.A;
        est.beta_greyworld[c] = bd;
      }
    }
    est.beta_D[c] = o.direct_attenuation == "greyworld" ? direct_attenuation(bz, bw, bm[c], est.beta[c], est.B_inf[c], o)
                                                         : est.beta[c];
    est.evidence[c] = backscatter_evidence(bz, by[c], est.beta[c], est.B_inf[c]);
  }
  est.water_weight = water_weight(est, o);
  est.fs_bounded = fs_bounded;
  est.fs_phi = o.forward_scatter_share;
  est.fs_G = est.fs_bounded ? 0.0 : o.forward_scatter * std::min({est.beta_D[0], est.beta_D[1], est.beta_D[2]});
  // The scene's mean colour: the plain inversion of the samples, weighted
  // by their Wiener reliability t^2 / (t^2 + t0^2) (extinct samples say
  // nothing about it).
  for (int c = 0; c < 3; ++c) {
    double sw = 0, swj = 0;
    for (size_t i = 0; i < zs.size(); ++i) {
      const double t = direct_transmission(est, c, zs[i]);
      const double B = est.B_inf[c] * (1 - std::exp(-est.beta[c] * zs[i]));
      const double w = t * t / (t * t + o.min_transmission * o.min_transmission);
      sw += w;
      swj += w * std::clamp((cs[i][2 - c] / 255.0 - B) / std::max(t, 1e-6), 0.0, 1.0);
    }
    est.prior_mean[c] = sw > 1e-9 ? swj / sw : 0.5;
  }
  // Grey-world white balance on the restored samples.
  std::array<double, 3> mean{0, 0, 0};
  for (size_t i = 0; i < zs.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const Inversion v = inversion_at(direct_transmission(est, c, zs[i]),
                                       est.B_inf[c] * (1 - std::exp(-est.beta[c] * zs[i])), est.prior_mean[c], o);
      mean[c] += std::clamp(v.gain * cs[i][2 - c] / 255.0 - v.offset, 0.0, 1.0);
    }
  double m = (mean[0] + mean[1] + mean[2]) / 3.0;
  for (int c = 0; c < 3; ++c)
    est.wb_gain[c] = mean[c] > 1e-6 ? std::pow(m / mean[c], o.white_balance) : 1.0;
  est.strength = water_strength(est);
  est.valid = true;
  return est;
}

}  // namespace seamesh
