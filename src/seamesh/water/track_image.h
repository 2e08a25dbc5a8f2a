#pragma once
// The grey image the tracker is given (Enhance.track_image).
//
// Modes:
//   auto      (default) enhanced, or raw when the enhancement is none.
//   enhanced  the enhancer's image for the tracker where it makes one
//             (physical with Enhance.track_noise_gain > 0), else the
//             luminance of the enhanced colour image (the texture's).
//   luma      the luminance of the raw frame through one global affine map
//             y' = gain (y - lo) + 8, clamped to [0, 255]. lo and gain come
//             from the lo_quantile and 1 - lo_quantile of the luma (sampled
//             on a grid), so the span between them fills [8, 247], with gain
//             in [1, max_gain]. The map is estimated every `every` frames and
//             moves slowly (in log gain by `smoothing` per estimate). A global
//             monotone map leaves BRIEF comparisons as they are and only
//             lowers the effective FAST threshold of a hazy frame; it does not
//             restore contrast that falls with range.
//   raw       the luminance of the raw frame.
// The default was chosen by full-system ATE over three water families,
// three types and three seeds (docs/results.md).
#include <opencv2/core.hpp>
#include <string>

#include "seamesh/core/option_table.h"
#include "seamesh/core/settings.h"

namespace seamesh {

struct TrackImageOptions {
  std::string mode = "auto";  // auto, luma, enhanced or raw
  // Quantile of the luma taken as the dark end (and 1 - it as the bright end).
  double lo_quantile = 0.005;
  // Cap of the global contrast gain.
  double max_gain = 4.0;
  // Weight of a new estimate in the running map (log gain, offset).
  double smoothing = 0.2;
  // Frames between estimates.
  int every = 10;

  // Throws SettingsError naming the bad field (Enhance.track_*).
  void check() const;
};

// The declaration of the Enhance.track_* keys.
const OptionTable<TrackImageOptions>& track_image_option_table();

// Reads Enhance.track_image, Enhance.track_quantile, Enhance.track_max_gain,
// Enhance.track_smoothing and Enhance.track_every. Throws SettingsError
// naming the key and the file.
TrackImageOptions read_track_image_options(const Settings& s);

class TrackImageMaker {
 public:
  // `enhance_method` resolves mode auto (Enhance.method: none gives raw).
  TrackImageMaker(const TrackImageOptions& o, const std::string& enhance_method);
  // raw_bgr, enhanced_bgr: CV_8UC3 of the same size (enhanced may be empty
  // unless mode is "enhanced"). enhancer_gray: the enhancer's own image for
  // the tracker (Enhancer::track_gray()), CV_8UC1 of that size or empty;
  // mode "enhanced" returns it where given, else the enhanced luminance.
  // Returns CV_8UC1 of that size. Stateful: feed frames in sequence order.
  // Throws Error on a type or size mismatch.
  cv::Mat make(const cv::Mat& raw_bgr, const cv::Mat& enhanced_bgr, const cv::Mat& enhancer_gray = cv::Mat());
  // The mode in use (auto resolved).
  const std::string& mode() const { return o_.mode; }
  // The map in use for the last frame (luma mode; gain 1, lo 0 otherwise).
  double gain() const { return gain_; }
  double lo() const { return lo_; }

 private:
  TrackImageOptions o_;
  int frames_since_ = -1;
  double gain_ = 1.0, lo_ = 0.0;
  bool have_ = false;
  cv::Mat lut_;
};

}  // namespace seamesh
