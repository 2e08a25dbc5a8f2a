#pragma once
// Underwater image formation: the model families, the Jerlov water presets
// and the water.yaml record written beside a degraded dataset. Four
// families (WaterModel; docs/water_models.md has each formula and source):
//   jaffe    Jaffe-McGlamery with McGlamery forward scatter (below; degrade.cc)
//   revised  Akkaynak and Treibitz 2018, spectral (spectral_water.h)
//   uwcnn    the UWCNN synthesis, homogeneous global light (uwcnn_water.h)
//   psf      attenuated direct signal convolved with a unit-energy,
//            range-dependent PSF, no forward-scatter gain, and a veiling light
//            of its own (psf_water.h)
//
// Jaffe-McGlamery, per colour channel c, with z the distance from the camera
// in metres (the frame's depth_m times range_scale; we use depth along the
// optical axis as the range, which at the 62 deg field of view of a Kinect is
// within 15 % of the ray length and keeps the degradation and the enhancer
// consistent; every family uses this z):
//   direct        D_c = J_c * L_c(x) * exp(-beta_c z)
//   forward       F_c = (D_c (*) g_sigma(z)) * max(0, exp(-G z) - exp(-beta_c z))
//                 g_sigma a Gaussian PSF with sigma_px = psf_sigma_px_per_m * z
//   backscatter   B_c = Binf_c * (1 - exp(-beta_c z))
//   image         I_c = D_c + F_c + B_c, then shot + read noise, rounded to 8 bits.
// L_c(x) is 1 without artificial light; with the light it is the
// source-to-object attenuation exp(-beta_c d_L) times cos(theta) / d_L^2
// (normalised to 1 at light.reference_m along the optical axis).
// The light, the noise and the invalid-depth rule are shared by all families.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace seamesh {

enum class WaterModel { kJaffe, kRevised, kUwcnn, kPsf };

// The names of the families, in enum order: jaffe, revised, uwcnn, psf.
const std::vector<std::string>& water_model_names();
std::string water_model_name(WaterModel m);
// Throws Error naming `name` and listing the valid names.
WaterModel water_model_from_name(const std::string& name);

// An artificial light at an offset from the camera (camera frame: x right,
// y down, z forward, metres). Off by default.
struct WaterLight {
  bool enabled = false;
  std::array<double, 3> offset_m = {0.0, -0.3, 0.0};  // 30 cm above the lens, a typical AUV strobe mount
  double reference_m = 2.0;  // distance at which the (cosine 1) irradiance is normalised to 1
  // Camera intrinsics used to back-project pixels for the light geometry;
  // 0 = derived from the image size with a 62 deg horizontal field of view.
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

// Which fields each family reads: all read beta, light, the noise,
// range_scale and fallback_depth_m; jaffe also B_inf, G and
// psf_sigma_px_per_m; revised also B_inf; uwcnn also global_light; psf also
// psf_angle_rad, scatter_albedo, ambient_depth_m and veil (not B_inf, G or
// psf_sigma_px_per_m).
struct WaterParams {
  std::string name = "custom";
  WaterModel model = WaterModel::kJaffe;
  // Attenuation coefficient per metre, index 0 = R, 1 = G, 2 = B (RGB order,
  // as the Jerlov tables; images are BGR). beta = -ln(per-metre transmission).
  std::array<double, 3> beta = {0.40, 0.31, 0.40};
  // Veiling light (backscatter at infinity), RGB, in [0,1] of full scale.
  std::array<double, 3> B_inf = {0.15, 0.50, 0.30};
  // uwcnn's homogeneous global background light A, the same in R, G and B,
  // in [0,1] of full scale (default: see uwcnn_water.h).
  double global_light = 0.9;
  // McGlamery's empirical forward-scatter factor G (1/m), 0 <= G; the weight
  // exp(-Gz) - exp(-beta z) is clamped at 0 where G >= beta.
  double G = 0.15;
  // PSF width growth: sigma in pixels per metre of range.
  double psf_sigma_px_per_m = 0.25;
  // psf: rms angle of one small-angle scattering event (radians); the
  // Gaussian PSF's angular sigma is psf_angle_rad sqrt(b_c z / 3),
  // b_c = scatter_albedo_c beta_c (psf_water.h).
  double psf_angle_rad = 0.004;
  // psf: single-scattering albedo b/c per channel (RGB): the share of the
  // attenuation that is scattering. Coastal water: red mostly absorbed.
  std::array<double, 3> scatter_albedo = {0.45, 0.75, 0.65};
  // psf: depth of the water column above the scene lit by the sun (m); the
  // veil is scatter_albedo_c exp(-beta_c ambient_depth_m) unless `veil` is set.
  double ambient_depth_m = 2.0;
  // psf: veiling light override (RGB in [0,1]); all negative = derived.
  std::array<double, 3> veil = {-1, -1, -1};
  WaterLight light;
  // Sensor noise in 8-bit digital numbers (DN): shot noise variance
  // shot_dn2_per_dn * signal, plus Gaussian read noise of read_sigma_dn.
  // Defaults: a full well of about 5000 e- over 255 DN (20 e-/DN, so 0.05
  // DN^2 per DN) and 0.8 DN read noise, a small machine-vision sensor.
  double shot_dn2_per_dn = 0.05;
  double read_sigma_dn = 0.8;
  // z = depth_m * range_scale: indoor scenes are 1-4 m deep, an AUV sees 1-10 m.
  double range_scale = 1.0;
  // Invalid depth (NaN, <= 0, inf) rule: filled from the nearest valid depth
  // by a push-pull pyramid (average of valid neighbours at the coarsest
  // level that has any); when the whole frame is invalid, fallback_depth_m.
  double fallback_depth_m = 3.0;

  // Throws Error naming the bad field.
  void check() const;
};

// The light each family's image tends to at infinite range (RGB, [0,1]):
// B_inf for jaffe and revised, global_light for uwcnn, the psf veil.
std::array<double, 3> veiling_light(const WaterParams& p);

// The Jerlov water types with a preset: I IA IB II III 1 3 5 7 9.
const std::vector<std::string>& jerlov_types();

// Preset for a Jerlov type (open ocean I..III, coastal 1..9). Transmission
// per metre from the UWCNN table (Li et al., Pattern Recognition 2020, after
// Jerlov 1976); B_inf a plausible veiling-light colour (see water_model.cc).
// Throws Error listing the valid types.
WaterParams water_preset(const std::string& jerlov_type);

// Every parameter as %YAML:1.0 text (flat Water.* keys: Water.model always,
// Water.global_light for uwcnn, Water.beta_B_per_m for revised, Water.psf.*
// for psf), and the atomic
// write of it to `path` (throws IoError). `extra` lines (e.g. "seed: 1")
// are appended verbatim.
std::string water_params_yaml(const WaterParams& p, const std::vector<std::string>& extra = {});
void write_water_yaml(const std::string& path, const WaterParams& p, const std::vector<std::string>& extra = {});

}  // namespace seamesh
