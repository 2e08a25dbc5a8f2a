#pragma once
// Exposure compensation (MappingOptions::exposure_compensation): the colour
// scale that brings a frame to the map's exposure.
#include <array>
#include <cstdint>
#include <vector>

namespace seamesh {

// A map point's colour and the colour a frame sees at it (RGB8).
struct ColourPair {
  std::array<uint8_t, 3> map;
  std::array<uint8_t, 3> image;
};

struct ExposureGainOptions {
  int min_samples = 30;   // fewer usable pairs: the gain is 1
  double max_gain = 1.6;  // a gain outside [1 / max_gain, max_gain]: 1 (the view changed, not the exposure)
};

// The median over `pairs` of (map colour) / (image colour), each the sum of
// the three channels (one gain, as auto-exposure and the sensor's gain
// apply; white balance is left alone). Dark pairs (a sum under 60) and
// saturated ones (a channel at 250 or more) say little and are skipped.
// Returns 1 with fewer than o.min_samples usable pairs or a gain outside
// [1 / o.max_gain, o.max_gain].
double exposure_gain(const std::vector<ColourPair>& pairs, const ExposureGainOptions& o = {});

}  // namespace seamesh
