#include "seamesh/water/enhancer.h"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <string>
#include <vector>

#include "seamesh/core/error.h"
#include "seamesh/water/classic_enhancer.h"
#include "seamesh/water/onnx_enhancer.h"
#include "seamesh/water/physical_enhancer.h"

namespace seamesh {

Enhancer::~Enhancer() = default;

namespace {

using E = EnhanceOptions;
using R = OptionRange;

OptionTable<E> make_table() {
  OptionTable<E> t("Enhancement",
                   "Read by `run`, `demo`, `enhance`, and by `map` only with `--enhance`; `--enhance` / `--method` "
                   "override `Enhance.method`. `(physical)` and `(classic)` mark the keys only that method reads.");
  t.text("Enhance.method", &E::method, "-",
         "`physical` (depth-aware restoration; needs depth), `classic` (white balance and stretch), `none`, or "
         "`onnx:FILE` (an image-to-image ONNX model, which reads no other Enhance.* key).")
      .rule("physical, classic, none or onnx:FILE");
  t.integer("Enhance.estimate_every", &E::estimate_every, R::at_least(1), "frames",
            "How often the water or colour statistics are re-estimated (physical, classic). Lower adapts faster "
            "and costs more.");
  t.real("Enhance.smoothing", &E::smoothing, R::left_open(0, 1), "-",
         "Weight of a new estimate in the running estimate; 1 = no temporal smoothing (physical, classic).");
  t.integer("Enhance.estimate_stride", &E::estimate_stride, R::closed(1, 32), "px",
            "Estimation samples every n-th pixel in x and y (physical, classic).");
  t.integer("Enhance.depth_bins", &E::depth_bins, R::closed(3, 100), "-",
            "Depth bins between the 2nd and 98th percentile of depth, in each of which the darkest pixels sample "
            "the backscatter (physical).");
  t.real("Enhance.dark_quantile", &E::dark_quantile, R::right_open(0, 0.5), "-",
         "Per-channel quantile in each bin taken as the backscatter sample (physical).");
  t.real("Enhance.min_transmission", &E::min_transmission, R::left_open(0, 1), "-",
         "Transmission at which the inversion stops trusting the measurement (physical): with `inversion: "
         "wiener` the knee where measurement and the scene's mean weigh equally (gain at most 1 / (2 value)); "
         "with `clamp` a floor that caps the gain at 1/value. Higher: less noise, less restoration at range.");
  t.choice("Enhance.inversion", &E::inversion, {"wiener", "clamp"},
           "How the inversion treats nearly extinct channels (physical). `wiener` weighs the measurement against "
           "the scene's mean colour by their reliability (gain t / (t^2 + min_transmission^2), t the direct "
           "transmission), so a far channel tends to the scene's mean instead of to black or to amplified noise; "
           "`clamp` divides by max(t, min_transmission).");
  t.real("Enhance.water_evidence", &E::water_evidence, R::closed(0, 100), "dark-sample scatters",
         "Negligible water is left alone (physical): the rise of the fitted backscatter over the scene's depth "
         "span, divided by the scatter of the darkest samples below the curve, must exceed this for any "
         "restoration; the restoration then grows linearly to full at twice the value. 0 = always restore. "
         "Lower it for very clear water at short range.");
  t.real("Enhance.white_balance", &E::white_balance, R::closed(0, 1), "-",
         "Strength of the grey-world white balance after the inversion; 0 = off, 1 = full (physical). Stronger "
         "removes more of the water's cast and desaturates.");
  t.integer("Enhance.pool_frames", &E::pool_frames, R::closed(1, 1000), "estimates",
            "Recent estimation frames whose depth-bin statistics are pooled in the fit (physical).");
  t.real("Enhance.denoise", &E::denoise, R::closed(0, 1), "-",
         "Gain-aware denoise inside the inversion (physical): the inversion multiplies sensor noise by its gain "
         "1/T(z); two detail bands keep their detail in proportion to the structure found above the sensor "
         "noise, estimated from the frames. 0 = off; 1 = where no structure is found the band's noise is "
         "removed; in between (1 - value) of the sensor's own noise power is kept.");
  t.real("Enhance.denoise_margin", &E::denoise_margin, R::closed(1, 100), "noise variances",
         "Structure margin of the fine band (pixel - 3x3 mean): detail is kept where the local luma variance "
         "exceeds 1 + (value - 1)(1 - 1/G^2) noise variances, G the luma noise gain (physical). Larger: fewer "
         "noise corners, and fewer weak real ones.");
  t.real("Enhance.denoise_margin_coarse", &E::denoise_margin_coarse, R::closed(1, 100), "band noise powers",
         "Structure margin of the coarse band (3x3 - 5x5 mean), against the band's own 7x7 energy, so smooth "
         "ramps and shading are not structure (physical). Lower keeps more weak corners.");
  t.real("Enhance.track_noise_gain", &E::track_noise_gain, R::closed(0, 100), "-",
         "The tracker's grey image (physical, with Enhance.track_image auto or enhanced): each channel's gain is "
         "capped so that it multiplies the sensor noise at most this much (the restored value scaled down "
         "where its gain is above); the texture keeps the full gain. 0 = off: the tracker reads the enhanced "
         "luminance. A lower cap darkens the far regions for the tracker: try it (e.g. 6) where the far water "
         "is blurred as well as dark; where the far detail is sharp it costs accuracy (docs/results.md).");
  t.real("Enhance.track_snr", &E::track_snr, R::closed(0, 1000), "signal / noise power",
         "The tracker's grey image chosen per 16 px region (physical, with Enhance.track_image auto or "
         "enhanced): the restored luminance where the fine detail's measured signal-to-noise power ratio s is "
         "high, the raw luminance (at the restored level, its contrast gain at most Enhance.track_snr_gain) where "
         "it is low, weight s / (s + value). 0 = off: the "
         "tracker reads the enhanced luminance. Higher falls back to the raw luminance sooner. The texture is "
         "not changed. Not with Enhance.track_noise_gain.");
  t.real("Enhance.track_snr_smoothing", &E::track_snr_smoothing, R::left_open(0, 1), "-",
         "With Enhance.track_snr: weight of a new frame's region weights in the running ones (1 = none). "
         "Lower keeps the tracker's image steadier and follows a moving scene more slowly.");
  t.real("Enhance.track_snr_gain", &E::track_snr_gain, R::closed(1, 16), "-",
         "With Enhance.track_snr: the largest contrast gain of the raw luminance where the detail is noise "
         "(never above the restoration's own gain there; 1: the sensor noise as captured). Higher keeps more "
         "weak detail for the tracker, and more noise.");
  t.choice("Enhance.forward_scatter_rule", &E::forward_scatter_rule, {"bounded", "ratio"},
           "How forward scatter enters the direct transmission (physical). Its gain acts as a near-constant "
           "exposure over the ranges seen, which the frames cannot tell from the scene's brightness, so "
           "`bounded` assumes the direct transmission t (2 - t)^phi, phi = forward_scatter_share, whatever the "
           "water; `ratio` uses McGlamery's G = forward_scatter x the smallest attenuation, for a water whose "
           "forward scatter was measured elsewhere.");
  t.real("Enhance.forward_scatter", &E::forward_scatter, R::closed(0, 1), "-",
         "With `forward_scatter_rule: ratio` only: G as a fraction of the smallest attenuation; 0 = none.");
  t.real("Enhance.forward_scatter_share", &E::forward_scatter_share, R::closed(0, 1), "-",
         "With `forward_scatter_rule: bounded` only: phi of the direct transmission t (2 - t)^phi, the share in "
         "log of the strongest forward-scatter gain assumed (0: none, as in the revised, UWCNN and PSF models; "
         "1: McGlamery's strongest; 0.5: the geometric mean). Lower it where the restoration looks too dark, "
         "raise it where it looks too bright.");
  t.real("Enhance.beta_min", &E::beta_min, R::above(0), "1/m", "Lower bound of the fitted attenuation (physical).")
      .rule("above 0, below beta_max");
  t.real("Enhance.beta_max", &E::beta_max, R::closed(1e-3, 100), "1/m",
         "Upper bound of the fitted attenuation (physical).");
  t.choice("Enhance.direct_attenuation", &E::direct_attenuation, {"shared", "greyworld"},
           "The direct signal's attenuation (physical): `shared` uses the backscatter's fitted beta, one per "
           "channel; `greyworld` fits the slope of the depth bins' means with the backscatter removed, shrunk "
           "towards it, which assumes reflectance does not change with range (indoor scenes break that).");
  t.real("Enhance.stretch_quantile", &E::stretch_quantile, R::right_open(0, 0.2), "-",
         "Each channel is stretched between this quantile and 1 minus it (classic).");
  t.real("Enhance.max_gain", &E::max_gain, R::closed(1, 100), "-", "Cap on the per-channel stretch gain (classic).");
  t.real("Enhance.clahe_clip", &E::clahe_clip, R::closed(0, 100), "-",
         "CLAHE clip limit on luminance; 0 = off (classic). Raising it adds local contrast (more ORB inliers on "
         "murky frames) at the cost of fidelity.");
  t.integer("Enhance.clahe_tiles", &E::clahe_tiles, R::closed(1, 64), "tiles per side",
            "The CLAHE grid (classic, with clahe_clip > 0).");
  t.cross_check([](const E& o) {
    const bool known = o.method == "none" || o.method == "physical" || o.method == "classic" ||
                       (o.method.rfind("onnx:", 0) == 0 && o.method.size() > 5);
    if (!known)
      throw SettingsError(fmt::format("key 'Enhance.method': unknown method '{}' (use none, physical, classic "
                                      "or onnx:FILE, e.g. onnx:model.onnx)",
                                      o.method));
    if (!(o.beta_max > o.beta_min)) throw SettingsError("key 'Enhance.beta_min' must be below Enhance.beta_max");
    if (o.track_snr > 0 && o.track_noise_gain > 0)
      throw SettingsError("key 'Enhance.track_snr': set it or Enhance.track_noise_gain, not both");
  });
  return t;
}

}  // namespace

const OptionTable<EnhanceOptions>& enhance_option_table() {
  static const OptionTable<EnhanceOptions> table = make_table();
  return table;
}

void EnhanceOptions::check() const { enhance_option_table().check(*this); }

EnhanceOptions read_enhance_options(const Settings& s) { return enhance_option_table().read(s); }

void check_enhance_input(const cv::Mat& bgr, const cv::Mat& depth_m, bool need_depth, const std::string& who) {
  if (bgr.empty() || bgr.type() != CV_8UC3) throw Error(who + ": colour image must be non-empty CV_8UC3");
  if (need_depth && depth_m.empty())
    throw Error(who + ": this method needs depth (an RGB-D frame); use 'classic', 'onnx:<file>' or 'none' for plain images");
  if (!depth_m.empty() && (depth_m.type() != CV_32FC1 || depth_m.size() != bgr.size()))
    throw Error(who + ": depth must be CV_32F and of the colour image's size");
}

namespace {
class NoneEnhancer final : public Enhancer {
 public:
  std::string name() const override { return "none"; }
  bool needs_depth() const override { return false; }
  cv::Mat enhance(const cv::Mat& bgr, const cv::Mat& depth_m) override {
    check_enhance_input(bgr, depth_m, false, "enhance none");
    return bgr.clone();
  }
};
}  // namespace

std::unique_ptr<Enhancer> make_enhancer(const EnhanceOptions& o) {
  o.check();
  if (o.method == "none") return std::make_unique<NoneEnhancer>();
  if (o.method == "physical") return std::make_unique<PhysicalEnhancer>(o);
  if (o.method == "classic") return std::make_unique<ClassicEnhancer>(o);
  const std::string file = o.method.substr(5);
  if (!std::ifstream(file).good()) throw Error("enhance: ONNX model file not found or unreadable: " + file);
  return make_onnx_enhancer(file);
}

}  // namespace seamesh
