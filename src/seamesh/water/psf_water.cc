#include "seamesh/water/psf_water.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace seamesh {

double psf_sigma_px(const WaterParams& p, int c, double z_m, double fx_px) {
  const double b = p.scatter_albedo[c] * p.beta[c];
  return fx_px * p.psf_angle_rad * std::sqrt(std::max(0.0, b * z_m) / 3.0);
}

std::vector<cv::Mat> psf_formation(const std::vector<cv::Mat>& J_bgr, const cv::Mat& z_m,
                                   const std::vector<cv::Mat>& light_bgr, const WaterParams& p) {
  const int W = z_m.cols, H = z_m.rows;
  const double fx = p.light.fx > 0 ? p.light.fx : 0.5 * W / std::tan(0.5 * 62.0 * CV_PI / 180.0);
  const std::array<double, 3> V = veiling_light(p);
  double zmax = 0;
  cv::minMaxLoc(z_m, nullptr, &zmax);
  std::vector<cv::Mat> out(3);
  for (int c = 0; c < 3; ++c) {  // plane c is BGR
    const int r = 2 - c;
    const double b = p.beta[r];
    cv::Mat D(H, W, CV_32F);
    for (int y = 0; y < H; ++y) {
      const float* zz = z_m.ptr<float>(y);
      const float* jj = J_bgr[c].ptr<float>(y);
      const float* ll = light_bgr.empty() ? nullptr : light_bgr[c].ptr<float>(y);
      float* dd = D.ptr<float>(y);
      for (int x = 0; x < W; ++x) dd[x] = static_cast<float>(jj[x] * (ll ? ll[x] : 1.f) * std::exp(-b * zz[x]));
    }
    // The spatially varying blur: the direct plane blurred at sigma levels
    // 0.5 px apart, read per pixel by linear interpolation in sigma.
    const double smax = psf_sigma_px(p, r, zmax, fx);
    const int nlev = smax > 0.05 ? std::max(2, static_cast<int>(std::ceil(smax / 0.5)) + 1) : 1;
    const double sstep = nlev > 1 ? smax / (nlev - 1) : 1.0;
    std::vector<cv::Mat> blurred(nlev);
    for (int l = 0; l < nlev; ++l) {
      const double s = l * sstep;
      if (s < 0.05) blurred[l] = D;
      else cv::GaussianBlur(D, blurred[l], cv::Size(), s, s, cv::BORDER_REFLECT);
    }
    cv::Mat I(H, W, CV_32F);
    for (int y = 0; y < H; ++y) {
      const float* zz = z_m.ptr<float>(y);
      float* ii = I.ptr<float>(y);
      for (int x = 0; x < W; ++x) {
        const double zv = zz[x];
        double dv = blurred[0].ptr<float>(y)[x];
        if (nlev > 1) {
          const double sl = psf_sigma_px(p, r, zv, fx) / sstep;
          const int l0 = std::min(nlev - 1, static_cast<int>(sl));
          const int l1 = std::min(nlev - 1, l0 + 1);
          const double a = std::min(1.0, sl - l0);
          dv = (1 - a) * blurred[l0].ptr<float>(y)[x] + a * blurred[l1].ptr<float>(y)[x];
        }
        ii[x] = static_cast<float>(dv + V[r] * (1.0 - std::exp(-b * zv)));
      }
    }
    out[c] = I;
  }
  return out;
}

}  // namespace seamesh
