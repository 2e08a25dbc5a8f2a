#pragma once
// Image enhancement before tracking and texturing: one interface, several
// back-ends chosen by name in the settings (Enhance.method) or on the CLI.
//
//   none          the input, unchanged (a copy)
//   physical      depth-aware, Sea-thru style (physical_enhancer.h): needs depth
//   classic       white balance (robust per-channel stretch), optional CLAHE on luminance
//   onnx:<file>   an ONNX image-to-image network through OpenCV DNN (onnx_enhancer.h)
//
// Every back-end returns an image of the input's size with the same pixel
// geometry: tracking and texturing rely on pixel alignment with depth.
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "seamesh/core/option_table.h"
#include "seamesh/core/settings.h"

namespace seamesh {

// Keys, ranges and documentation of every field: enhancer.cc
// (`seamesh settings`); how the defaults were chosen: docs/results.md.
struct EnhanceOptions {
  // "none", "physical", "classic" or "onnx:<model file>".
  std::string method = "physical";

  // Shared by physical and classic: amortised estimation.
  int estimate_every = 10;
  double smoothing = 0.3;
  int estimate_stride = 4;

  // Physical: backscatter sampling and the inversion.
  int depth_bins = 10;
  double dark_quantile = 0.01;
  double min_transmission = 0.1;
  // "wiener" (linear least-squares estimate against the scene's mean colour)
  // or "clamp" (divide by max(t, min_transmission)); water_estimation.h.
  std::string inversion = "clamp";
  // Backscatter significance below which no water is assumed (identity).
  double water_evidence = 1.0;
  double white_balance = 0.35;
  int pool_frames = 8;
  // Gain-aware spatial denoise inside the inversion (physical_enhancer.h).
  double denoise = 0.5;
  double denoise_margin = 18.0;
  double denoise_margin_coarse = 9.0;
  // Cap on the sensor-noise gain of the tracker's grey image, per channel
  // (track_gray(); 0 = the enhanced luminance itself).
  double track_noise_gain = 0.0;
  // The tracker's image chosen per region by the fine detail's measured
  // signal-to-noise (track_snr.h; 0 = off), its temporal smoothing and the
  // largest contrast gain of its raw fallback.
  double track_snr = 0.0;
  double track_snr_smoothing = 0.5;
  double track_snr_gain = 8.0;
  // Forward scatter: "bounded" (a fixed share, forward_scatter_share, of the
  // strongest gain, whatever the water) or "ratio" (McGlamery's
  // G = forward_scatter * the smallest direct attenuation).
  std::string forward_scatter_rule = "bounded";
  double forward_scatter = 0.0;
  // phi of T_D = t (2 - t)^phi under rule bounded (water_estimation.h).
  double forward_scatter_share = 0.0;
  // Limits of the fitted attenuation coefficient, per metre of depth.
  double beta_min = 0.01, beta_max = 6.0;
  // The direct signal's attenuation: "shared" (the backscatter's beta) or
  // "greyworld" (the slope of the bin means over depth, physical_enhancer.cc).
  std::string direct_attenuation = "shared";

  // Classic: per-channel stretch, gain cap and CLAHE (0 clip = none).
  double stretch_quantile = 0.01;
  double max_gain = 2.0;
  double clahe_clip = 0.0;
  int clahe_tiles = 8;

  // Throws SettingsError naming the key of a bad value.
  void check() const;
};

// The declaration of every Enhance.* key except Enhance.track_* (track_image.h).
const OptionTable<EnhanceOptions>& enhance_option_table();

// Reads the Enhance.* keys of the table, defaults where absent
// (settings/water_example.yaml lists them all). Throws SettingsError naming the key.
EnhanceOptions read_enhance_options(const Settings& s);

class Enhancer {
 public:
  virtual ~Enhancer();
  virtual std::string name() const = 0;
  virtual bool needs_depth() const = 0;
  // bgr: CV_8UC3; depth_m: CV_32F metres, NaN (or <= 0) = invalid, same size;
  // may be empty for methods without depth. Returns CV_8UC3 of the same size
  // (never changes geometry). Stateful: water estimates are smoothed over
  // time, so feed frames in sequence order. Throws Error on a type or size
  // mismatch, or missing depth for a method that needs it.
  virtual cv::Mat enhance(const cv::Mat& bgr, const cv::Mat& depth_m) = 0;
  // Forces a fresh estimate on the next frame (e.g. on a keyframe).
  virtual void request_estimate() {}
  // The grey image made for the tracker with the last enhance() (CV_8UC1 of
  // its size), or empty where the back-end makes none (the tracker then
  // takes the enhanced image's luminance).
  virtual cv::Mat track_gray() const { return cv::Mat(); }
};

// Throws Error naming an unknown method or a missing ONNX file.
std::unique_ptr<Enhancer> make_enhancer(const EnhanceOptions& options);

// Checks the input image common to all back-ends; `who` names the caller.
void check_enhance_input(const cv::Mat& bgr, const cv::Mat& depth_m, bool need_depth, const std::string& who);

}  // namespace seamesh
