#include "seamesh/water/track_image.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"
#include "seamesh/water/histogram.h"

namespace seamesh {
namespace {

// Output levels the luma span is mapped to (a margin for the frames between
// estimates, whose span may be a little wider).
constexpr double kOutLo = 8.0, kOutHi = 247.0;

}  // namespace

const OptionTable<TrackImageOptions>& track_image_option_table() {
  using T = TrackImageOptions;
  using R = OptionRange;
  static const OptionTable<T> table = [] {
    OptionTable<T> t("Enhancement", "");
    t.choice("Enhance.track_image", &T::mode, {"auto", "luma", "enhanced", "raw"},
             "The grey image the tracker gets. `enhanced`: the luminance of the enhanced image (the "
             "texture's), or with `physical` and Enhance.track_noise_gain > 0 its noise-capped version; `luma`: the raw luminance through one slowly moving global contrast stretch; `raw`: "
             "the raw luminance; `auto`: `enhanced`, or `raw` when Enhance.method is `none`. tracking.csv "
             "records it per frame.");
    t.real("Enhance.track_quantile", &T::lo_quantile, R::closed(0, 0.2), "-",
           "`luma` only: the luma quantile mapped to the dark end (and 1 - it to the bright end).");
    t.real("Enhance.track_max_gain", &T::max_gain, R::closed(1, 64), "-",
           "`luma` only: cap on its contrast gain. Higher lifts hazier frames and amplifies noise with them.");
    t.real("Enhance.track_smoothing", &T::smoothing, R::left_open(0, 1), "-",
           "`luma` only: weight of a new estimate in the running map (1 = none).");
    t.integer("Enhance.track_every", &T::every, R::closed(1, 100000), "frames",
              "`luma` only: frames between estimates of the map.");
    return t;
  }();
  return table;
}

void TrackImageOptions::check() const { track_image_option_table().check(*this); }

TrackImageOptions read_track_image_options(const Settings& s) { return track_image_option_table().read(s); }

TrackImageMaker::TrackImageMaker(const TrackImageOptions& o, const std::string& enhance_method) : o_(o) {
  o_.check();
  if (o_.mode == "auto") o_.mode = enhance_method == "none" ? "raw" : "enhanced";
}

cv::Mat TrackImageMaker::make(const cv::Mat& raw_bgr, const cv::Mat& enhanced_bgr, const cv::Mat& enhancer_gray) {
  if (raw_bgr.empty() || raw_bgr.type() != CV_8UC3) throw Error("track image: colour image must be non-empty CV_8UC3");
  cv::Mat gray;
  if (o_.mode == "enhanced") {
    if (enhanced_bgr.type() != CV_8UC3 || enhanced_bgr.size() != raw_bgr.size())
      throw Error("track image: the enhanced image must be CV_8UC3 of the raw image's size");
    if (!enhancer_gray.empty()) {
      if (enhancer_gray.type() != CV_8UC1 || enhancer_gray.size() != raw_bgr.size())
        throw Error("track image: the enhancer's tracker image must be CV_8UC1 of the raw image's size");
      return enhancer_gray;
    }
    cv::cvtColor(enhanced_bgr, gray, cv::COLOR_BGR2GRAY);
    return gray;
  }
  cv::cvtColor(raw_bgr, gray, cv::COLOR_BGR2GRAY);
  if (o_.mode == "raw") return gray;

  if (frames_since_ < 0 || frames_since_ + 1 >= o_.every) {
    std::array<int, 256> hist{};
    int n = 0;
    for (int y = 2; y < gray.rows; y += 4) {
      const uchar* p = gray.ptr<uchar>(y);
      for (int x = 2; x < gray.cols; x += 4, ++n) ++hist[p[x]];
    }
    const LevelSpan span = quantile_span(hist, n, o_.lo_quantile);
    const int vlo = span.lo, vhi = span.hi;
    const double gain = std::clamp((kOutHi - kOutLo) / std::max(1, vhi - vlo), 1.0, o_.max_gain);
    // A capped gain keeps the span's centre at the output's centre.
    const double lo = 0.5 * (vlo + vhi) - 0.5 * (kOutHi - kOutLo) / gain;
    if (!have_) {
      gain_ = gain;
      lo_ = lo;
      have_ = true;
    } else {
      const double a = o_.smoothing;
      gain_ = std::exp((1 - a) * std::log(gain_) + a * std::log(gain));
      lo_ = (1 - a) * lo_ + a * lo;
    }
    lut_.create(1, 256, CV_8U);
    for (int v = 0; v < 256; ++v)
      lut_.at<uchar>(0, v) = cv::saturate_cast<uchar>(gain_ * (v - lo_) + kOutLo);
    frames_since_ = 0;
  } else {
    ++frames_since_;
  }
  cv::Mat out;
  cv::LUT(gray, lut_, out);
  return out;
}

}  // namespace seamesh
