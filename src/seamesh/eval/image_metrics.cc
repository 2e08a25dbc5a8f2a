#include "seamesh/eval/image_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

void check_pair(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask, const char* who) {
  if (a.empty() || a.size() != b.size() || a.type() != b.type() || a.depth() != CV_8U)
    throw Error(std::string(who) + ": images must be non-empty 8-bit of the same size and type");
  if (!mask.empty() && (mask.size() != a.size() || mask.type() != CV_8UC1))
    throw Error(std::string(who) + ": mask must be CV_8UC1 of the image size");
}

}  // namespace

double psnr(const cv::Mat& a, const cv::Mat& b, cv::InputArray mask_in) {
  cv::Mat mask = mask_in.getMat();
  check_pair(a, b, mask, "psnr");
  const int ch = a.channels();
  double sse = 0;
  size_t n = 0;
  for (int y = 0; y < a.rows; ++y) {
    const uchar* pa = a.ptr<uchar>(y);
    const uchar* pb = b.ptr<uchar>(y);
    const uchar* pm = mask.empty() ? nullptr : mask.ptr<uchar>(y);
    for (int x = 0; x < a.cols; ++x) {
      if (pm && !pm[x]) continue;
      for (int c = 0; c < ch; ++c) {
        double d = double(pa[x * ch + c]) - pb[x * ch + c];
        sse += d * d;
      }
      n += ch;
    }
  }
  if (n == 0 || sse == 0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(255.0 * 255.0 / (sse / n));
}

double ssim(const cv::Mat& a, const cv::Mat& b, cv::InputArray mask_in) {
  cv::Mat mask = mask_in.getMat();
  check_pair(a, b, mask, "ssim");
  const double C1 = std::pow(0.01 * 255, 2), C2 = std::pow(0.03 * 255, 2);
  std::vector<cv::Mat> ca, cb;
  cv::split(a, ca);
  cv::split(b, cb);
  // skimage normalises the Gaussian window's variance with N/(N-1); with a
  // Gaussian window it uses the unbiased factor too (use_sample_covariance).
  const double np = 11 * 11, cov_norm = np / (np - 1);
  const int pad = 5;
  double total = 0;
  for (size_t c = 0; c < ca.size(); ++c) {
    cv::Mat x, y;
    ca[c].convertTo(x, CV_64F);
    cb[c].convertTo(y, CV_64F);
    auto blur = [](const cv::Mat& m) {
      cv::Mat r;
      cv::GaussianBlur(m, r, cv::Size(11, 11), 1.5, 1.5, cv::BORDER_REFLECT);
      return r;
    };
    cv::Mat mx = blur(x), my = blur(y);
    cv::Mat sxx = (blur(x.mul(x)) - mx.mul(mx)) * cov_norm;
    cv::Mat syy = (blur(y.mul(y)) - my.mul(my)) * cov_norm;
    cv::Mat sxy = (blur(x.mul(y)) - mx.mul(my)) * cov_norm;
    double sum = 0;
    size_t n = 0;
    for (int r = pad; r < a.rows - pad; ++r) {
      const uchar* pm = mask.empty() ? nullptr : mask.ptr<uchar>(r);
      for (int q = pad; q < a.cols - pad; ++q) {
        if (pm && !pm[q]) continue;
        double ux = mx.at<double>(r, q), uy = my.at<double>(r, q);
        double v = ((2 * ux * uy + C1) * (2 * sxy.at<double>(r, q) + C2)) /
                   ((ux * ux + uy * uy + C1) * (sxx.at<double>(r, q) + syy.at<double>(r, q) + C2));
        sum += v;
        ++n;
      }
    }
    if (n == 0) return std::numeric_limits<double>::quiet_NaN();
    total += sum / n;
  }
  return total / ca.size();
}

namespace {

double trimmed_mean(std::vector<double>& v, double al, double ar) {
  std::sort(v.begin(), v.end());
  const size_t K = v.size();
  const size_t tl = static_cast<size_t>(std::ceil(al * K)), tr = static_cast<size_t>(std::floor(ar * K));
  if (tl + tr >= K) return 0;
  double s = 0;
  for (size_t i = tl; i < K - tr; ++i) s += v[i];
  return s / (K - tl - tr);
}

// EME over bs x bs blocks: 2/(k1 k2) sum log(max/min), blocks with a zero skipped.
double eme(const cv::Mat& m, int bs) {
  const int k1 = m.cols / bs, k2 = m.rows / bs;
  if (k1 == 0 || k2 == 0) return 0;
  double val = 0;
  for (int by = 0; by < k2; ++by)
    for (int bx = 0; bx < k1; ++bx) {
      double mn, mx;
      cv::minMaxLoc(m(cv::Rect(bx * bs, by * bs, bs, bs)), &mn, &mx);
      if (mn > 0 && mx > 0) val += std::log(mx / mn);
    }
  return 2.0 / (k1 * k2) * val;
}

}  // namespace

UiqmParts uiqm_parts(const cv::Mat& bgr) {
  if (bgr.empty() || bgr.type() != CV_8UC3) throw Error("uiqm: image must be non-empty CV_8UC3");
  cv::Mat f;
  bgr.convertTo(f, CV_64F);
  std::vector<cv::Mat> ch;
  cv::split(f, ch);
  const cv::Mat &B = ch[0], &G = ch[1], &R = ch[2];
  UiqmParts p;
  // UICM
  {
    const size_t n = bgr.total();
    std::vector<double> rg(n), yb(n);
    cv::Mat RG = R - G, YB = 0.5 * (R + G) - B;
    RG = RG.reshape(1, 1);
    YB = YB.reshape(1, 1);
    for (size_t i = 0; i < n; ++i) {
      rg[i] = RG.at<double>(0, static_cast<int>(i));
      yb[i] = YB.at<double>(0, static_cast<int>(i));
    }
    double mrg = trimmed_mean(rg, 0.1, 0.1), myb = trimmed_mean(yb, 0.1, 0.1);
    double srg = 0, syb = 0;
    for (size_t i = 0; i < n; ++i) {
      srg += (rg[i] - mrg) * (rg[i] - mrg);
      syb += (yb[i] - myb) * (yb[i] - myb);
    }
    srg /= n;
    syb /= n;
    p.uicm = -0.0268 * std::sqrt(mrg * mrg + myb * myb) + 0.1586 * std::sqrt(srg + syb);
  }
  // UISM
  {
    const double lambda[3] = {0.299, 0.587, 0.114};
    const cv::Mat* chans[3] = {&R, &G, &B};
    p.uism = 0;
    for (int c = 0; c < 3; ++c) {
      cv::Mat dx, dy, mag;
      cv::Sobel(*chans[c], dx, CV_64F, 1, 0, 3, 1, 0, cv::BORDER_REFLECT);
      cv::Sobel(*chans[c], dy, CV_64F, 0, 1, 3, 1, 0, cv::BORDER_REFLECT);
      cv::magnitude(dx, dy, mag);
      double mx;
      cv::minMaxLoc(mag, nullptr, &mx);
      if (mx > 0) mag *= 255.0 / mx;
      p.uism += lambda[c] * eme(mag.mul(*chans[c]), 10);
    }
  }
  // UIConM (logAMEE over all three channels of each block)
  {
    const int bs = 10, k1 = f.cols / bs, k2 = f.rows / bs;
    double val = 0;
    for (int by = 0; by < k2; ++by)
      for (int bx = 0; bx < k1; ++bx) {
        double mn, mx;
        cv::minMaxLoc(f(cv::Rect(bx * bs, by * bs, bs, bs)).reshape(1), &mn, &mx);
        double top = mx - mn, bot = mx + mn;
        if (top > 0 && bot > 0) val += (top / bot) * std::log(top / bot);
      }
    p.uiconm = (k1 * k2) > 0 ? -val / (k1 * k2) : 0;
  }
  p.uiqm = 0.0282 * p.uicm + 0.2953 * p.uism + 3.5753 * p.uiconm;
  return p;
}

double uciqe(const cv::Mat& bgr) {
  if (bgr.empty() || bgr.type() != CV_8UC3) throw Error("uciqe: image must be non-empty CV_8UC3");
  cv::Mat f, lab;
  bgr.convertTo(f, CV_32F, 1.0 / 255.0);
  cv::cvtColor(f, lab, cv::COLOR_BGR2Lab);  // L 0..100, a b about -128..127
  const size_t n = bgr.total();
  std::vector<double> L(n), C(n);
  double cs = 0, css = 0, ss = 0;
  size_t i = 0;
  for (int y = 0; y < lab.rows; ++y) {
    const cv::Vec3f* p = lab.ptr<cv::Vec3f>(y);
    for (int x = 0; x < lab.cols; ++x, ++i) {
      double l = p[x][0] / 100.0, c = std::hypot(p[x][1], p[x][2]) / 100.0;
      L[i] = l;
      C[i] = c;
      cs += c;
      css += c * c;
      double d = std::hypot(c, l);
      ss += d > 0 ? c / d : 0;
    }
  }
  double mc = cs / n, sigma_c = std::sqrt(std::max(0.0, css / n - mc * mc));
  auto q = [&](double fr) {
    size_t k = static_cast<size_t>(fr * (n - 1));
    std::nth_element(L.begin(), L.begin() + k, L.end());
    return L[k];
  };
  double con_l = q(0.99) - q(0.01);
  return 0.4680 * sigma_c + 0.2745 * con_l + 0.2576 * (ss / n);
}

}  // namespace seamesh
