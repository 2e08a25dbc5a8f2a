#pragma once
// The "psf" family: the standard image-formation model in which the direct
// signal is attenuated and then blurred by a range-dependent point-spread
// function, with no forward-scatter gain, plus backscatter towards a veiling
// light that has its own origin. Per channel c (RGB), z the range in metres:
//   I_c = (J_c L_c exp(-beta_c z)) (*) PSF_c(z) + V_c (1 - exp(-beta_c z))
// then the shared shot + read noise (water_model.h).
//
// PSF_c(z): a unit-sum Gaussian (it moves energy, never adds any), whose
// angular sigma is that of a small-angle multiple-scattering random walk:
// b_c z / (scattering events) each deflecting by an rms angle theta_0, seen
// from the camera after averaging over where along the path they happen
// (the 1/3 of a uniform position), sigma_theta = theta_0 sqrt(b_c z / 3),
// b_c = omega_c beta_c the scattering coefficient (Wells' small-angle
// theory; see docs/water_models.md). In pixels sigma = f sigma_theta, f the
// focal length (WaterParams::light.fx, or 62 deg horizontal field of view).
// The blur is per channel (b differs) and grows as sqrt(z), unlike jaffe's
// one linear width.
//
// V_c: scatter_albedo_c exp(-beta_c ambient_depth_m), sunlight attenuated
// down to the scene and scattered back (or WaterParams::veil): a colour
// computed from different quantities than jaffe's B_inf table or uwcnn's A.
#include <opencv2/core.hpp>
#include <vector>

#include "seamesh/water/water_model.h"

namespace seamesh {

// sigma of PSF_c in pixels at range z_m for RGB channel c, with focal length fx_px.
double psf_sigma_px(const WaterParams& p, int c, double z_m, double fx_px);

// J_bgr three CV_32F planes in [0,1] (BGR), z_m CV_32F range in metres
// (valid everywhere), light_bgr empty or three CV_32F light factors. Returns
// three CV_32F planes (BGR) before noise and quantisation.
std::vector<cv::Mat> psf_formation(const std::vector<cv::Mat>& J_bgr, const cv::Mat& z_m,
                                   const std::vector<cv::Mat>& light_bgr, const WaterParams& p);

}  // namespace seamesh
