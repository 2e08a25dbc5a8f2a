#include "seamesh/water/degrade.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "seamesh/core/error.h"
#include "seamesh/water/depth_fill.h"
#include "seamesh/water/psf_water.h"
#include "seamesh/water/spectral_water.h"
#include "seamesh/water/uwcnn_water.h"

namespace seamesh {
namespace {

// Per-pixel source-to-object irradiance factor of the artificial light, per
// channel (BGR planes), normalised to 1 at reference_m on the optical axis.
std::vector<cv::Mat> light_factor(const cv::Mat& z_m, const WaterParams& p) {
  const WaterLight& L = p.light;
  const int W = z_m.cols, H = z_m.rows;
  double fx = L.fx, fy = L.fy, cx = L.cx, cy = L.cy;
  if (fx <= 0) {
    fx = fy = 0.5 * W / std::tan(0.5 * 62.0 * CV_PI / 180.0);
    cx = 0.5 * (W - 1);
    cy = 0.5 * (H - 1);
  }
  // 3D points in the (range-scaled) camera frame.
  cv::Mat X(H, W, CV_32FC3);
  for (int y = 0; y < H; ++y) {
    const float* z = z_m.ptr<float>(y);
    cv::Vec3f* P = X.ptr<cv::Vec3f>(y);
    for (int x = 0; x < W; ++x)
      P[x] = cv::Vec3f(static_cast<float>((x - cx) / fx * z[x]), static_cast<float>((y - cy) / fy * z[x]), z[x]);
  }
  // Normals from the cross product of the point-cloud gradients.
  std::vector<cv::Mat> out(3);
  for (auto& m : out) m.create(H, W, CV_32F);
  const cv::Vec3f Lpos(static_cast<float>(L.offset_m[0]), static_cast<float>(L.offset_m[1]),
                       static_cast<float>(L.offset_m[2]));
  const double ref2 = L.reference_m * L.reference_m;
  // Normalisation: on the optical axis at reference_m the light term is
  // exp(-beta * d_ref) * cos / d_ref^2; dividing by exp(-beta*d_ref)/d_ref^2
  // keeps the image brightness comparable to the unlit model.
  for (int y = 0; y < H; ++y) {
    const cv::Vec3f* P = X.ptr<cv::Vec3f>(y);
    const cv::Vec3f* Pu = X.ptr<cv::Vec3f>(std::max(0, y - 1));
    const cv::Vec3f* Pd = X.ptr<cv::Vec3f>(std::min(H - 1, y + 1));
    for (int x = 0; x < W; ++x) {
      cv::Vec3f dx = P[std::min(W - 1, x + 1)] - P[std::max(0, x - 1)];
      cv::Vec3f dy = Pd[x] - Pu[x];
      cv::Vec3f n = dx.cross(dy);
      double nn = cv::norm(n);
      cv::Vec3f toL = Lpos - P[x];
      double d = std::max(1e-3, cv::norm(toL));
      // Facing the camera when the normal is degenerate (depth edges, flat fill).
      double cosv = nn > 1e-12 ? std::abs(n.dot(toL)) / (nn * d) : 1.0;
      for (int c = 0; c < 3; ++c) {
        double b = p.beta[2 - c];  // plane c is BGR
        double f = std::exp(-b * (d - L.reference_m)) * cosv * ref2 / (d * d);
        out[c].ptr<float>(y)[x] = static_cast<float>(f);
      }
    }
  }
  return out;
}

// Jaffe-McGlamery (water_model.h) on linear planes: three CV_32F planes (BGR).
std::vector<cv::Mat> jaffe_formation(const std::vector<cv::Mat>& J, const cv::Mat& z,
                                     const std::vector<cv::Mat>& lightf, const WaterParams& p) {
  const int W = z.cols, H = z.rows;
  // Range levels for the spatially varying PSF: blur at a few sigmas and
  // interpolate per pixel linearly in sigma.
  double zmax = 0;
  cv::minMaxLoc(z, nullptr, &zmax);
  const double smax = p.psf_sigma_px_per_m * zmax;
  const int nlev = smax > 0 ? std::max(2, static_cast<int>(std::ceil(smax / 0.5)) + 1) : 1;
  const double sstep = nlev > 1 ? smax / (nlev - 1) : 1.0;

  std::vector<cv::Mat> out(3);
  for (int c = 0; c < 3; ++c) {
    const double b = p.beta[2 - c], Binf = p.B_inf[2 - c];
    cv::Mat D(H, W, CV_32F);
    for (int y = 0; y < H; ++y) {
      const float* zz = z.ptr<float>(y);
      const float* jj = J[c].ptr<float>(y);
      const float* ll = lightf.empty() ? nullptr : lightf[c].ptr<float>(y);
      float* dd = D.ptr<float>(y);
      for (int x = 0; x < W; ++x) dd[x] = static_cast<float>(jj[x] * (ll ? ll[x] : 1.f) * std::exp(-b * zz[x]));
    }
    std::vector<cv::Mat> blurred(nlev);
    for (int l = 0; l < nlev; ++l) {
      double s = l * sstep;
      if (s < 0.05) blurred[l] = D;
      else cv::GaussianBlur(D, blurred[l], cv::Size(), s, s, cv::BORDER_REFLECT);
    }
    cv::Mat I(H, W, CV_32F);
    for (int y = 0; y < H; ++y) {
      const float* zz = z.ptr<float>(y);
      const float* dd = D.ptr<float>(y);
      float* ii = I.ptr<float>(y);
      for (int x = 0; x < W; ++x) {
        double zv = zz[x];
        double t = std::exp(-b * zv);
        double wfs = std::max(0.0, std::exp(-p.G * zv) - t);
        double fsv = 0;
        if (wfs > 0) {
          double sl = nlev > 1 ? p.psf_sigma_px_per_m * zv / sstep : 0.0;
          int l0 = std::min(nlev - 1, static_cast<int>(sl));
          int l1 = std::min(nlev - 1, l0 + 1);
          double a = sl - l0;
          fsv = (1 - a) * blurred[l0].ptr<float>(y)[x] + a * blurred[l1].ptr<float>(y)[x];
        }
        ii[x] = static_cast<float>(dd[x] + wfs * fsv + Binf * (1.0 - t));
      }
    }
    out[c] = I;
  }
  return out;
}

// Sensor noise on the 8-bit scale, seeded (mt19937_64 is specified by the
// standard, normal_distribution by libstdc++: same bytes on this toolchain),
// then rounding to CV_8UC3.
cv::Mat add_noise_and_quantise(const std::vector<cv::Mat>& out, const WaterParams& p, uint64_t seed) {
  const int W = out[0].cols, H = out[0].rows;
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> n01(0.f, 1.f);
  const bool noisy = p.shot_dn2_per_dn > 0 || p.read_sigma_dn > 0;
  cv::Mat res(H, W, CV_8UC3);
  for (int y = 0; y < H; ++y) {
    cv::Vec3b* r = res.ptr<cv::Vec3b>(y);
    for (int x = 0; x < W; ++x)
      for (int c = 0; c < 3; ++c) {
        float v = out[c].ptr<float>(y)[x] * 255.f;
        if (noisy) {
          float sd = std::sqrt(static_cast<float>(p.shot_dn2_per_dn) * std::max(v, 0.f) +
                               static_cast<float>(p.read_sigma_dn * p.read_sigma_dn));
          v += sd * n01(rng);
        }
        r[x][c] = cv::saturate_cast<uchar>(v);
      }
  }
  return res;
}

}  // namespace

cv::Mat degrade_image(const cv::Mat& bgr, const cv::Mat& depth_m, const WaterParams& p, uint64_t seed) {
  p.check();
  if (bgr.empty() || bgr.type() != CV_8UC3) throw Error("degrade_image: colour image must be non-empty CV_8UC3");
  if (depth_m.type() != CV_32FC1 || depth_m.size() != bgr.size())
    throw Error("degrade_image: depth must be CV_32F and the size of the colour image (" +
                std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows) + ")");
  cv::Mat z = fill_invalid_depth(depth_m, static_cast<float>(p.fallback_depth_m / p.range_scale));
  z *= p.range_scale;

  std::vector<cv::Mat> J(3);
  cv::Mat f;
  bgr.convertTo(f, CV_32F, 1.0 / 255.0);
  cv::split(f, J);
  std::vector<cv::Mat> lightf;
  if (p.light.enabled) lightf = light_factor(z, p);

  std::vector<cv::Mat> out;
  switch (p.model) {
    case WaterModel::kJaffe: out = jaffe_formation(J, z, lightf, p); break;
    case WaterModel::kRevised: out = revised_formation(J, z, lightf, p); break;
    case WaterModel::kUwcnn: out = uwcnn_formation(J, z, lightf, p); break;
    case WaterModel::kPsf: out = psf_formation(J, z, lightf, p); break;
  }
  SEAMESH_CHECK(out.size() == 3, "every water model gives three planes");
  return add_noise_and_quantise(out, p, seed);
}

}  // namespace seamesh
