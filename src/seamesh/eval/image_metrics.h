#pragma once
// Image quality metrics with their standard definitions.
//
// Full reference (a, b: CV_8UC3 or CV_8UC1 of the same size; mask: optional
// CV_8UC1, non-zero = pixel counted; an empty mask counts every pixel):
//   psnr  10 log10(255^2 / MSE), MSE over counted pixels x channels;
//         +infinity for identical images (or an empty mask selection).
//   ssim  Wang et al. 2004 with an 11x11 Gaussian window sigma 1.5, K1 0.01,
//         K2 0.03, L 255, per channel then averaged (skimage's
//         gaussian_weights=True convention); the SSIM map is averaged over
//         counted pixels at least 5 px from the border (skimage's crop).
// Both throw Error on a size or type mismatch.
//
// No reference (CV_8UC3 BGR):
//   uiqm   Panetta, Gao & Agaian 2016: 0.0282 UICM + 0.2953 UISM + 3.5753 UIConM,
//          UICM with alpha-trimmed (0.1, 0.1) RG / YB statistics, UISM the
//          EME of Sobel-magnitude x channel over 10x10 blocks weighted
//          0.299/0.587/0.114, UIConM the logAMEE of 10x10 blocks.
//   uciqe  Yang & Sowmya 2015: 0.4680 sigma_c + 0.2745 con_l + 0.2576 mu_s in
//          CIELab with L/100, chroma sqrt(a^2+b^2)/100, con_l the spread of L
//          between its 1st and 99th percentile, mu_s the mean saturation
//          C / sqrt(C^2 + L^2).
#include <opencv2/core.hpp>

namespace seamesh {

double psnr(const cv::Mat& a, const cv::Mat& b, cv::InputArray mask = cv::noArray());
double ssim(const cv::Mat& a, const cv::Mat& b, cv::InputArray mask = cv::noArray());

struct UiqmParts {
  double uicm = 0, uism = 0, uiconm = 0, uiqm = 0;
};
UiqmParts uiqm_parts(const cv::Mat& bgr);
inline double uiqm(const cv::Mat& bgr) { return uiqm_parts(bgr).uiqm; }
double uciqe(const cv::Mat& bgr);

}  // namespace seamesh
