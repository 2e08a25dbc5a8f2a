#include "seamesh/mapping/exposure.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace seamesh {
namespace {

uint8_t u8(double v) { return static_cast<uint8_t>(std::clamp(v + 0.5, 0.0, 255.0)); }

// Map colours, and the image seen at `gain` below the map's exposure with noise.
std::vector<ColourPair> pairs_with_gain(double gain, int n, double noise_dn, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> colour(40.0, 200.0);
  std::normal_distribution<double> noise(0.0, noise_dn);
  std::vector<ColourPair> pairs;
  for (int i = 0; i < n; ++i) {
    ColourPair p;
    for (int k = 0; k < 3; ++k) {
      const double m = colour(rng);
      p.map[k] = u8(m);
      p.image[k] = u8(m / gain + noise(rng));
    }
    pairs.push_back(p);
  }
  return pairs;
}

TEST(ExposureGain, RecoversAKnownGainFromNoisyPairs) {
  for (double gain : {0.75, 1.0, 1.2, 1.5}) {
    const double g = exposure_gain(pairs_with_gain(gain, 300, 2.0, 9));
    EXPECT_NEAR(g, gain, 0.02 * gain) << "gain " << gain;
  }
}

TEST(ExposureGain, IgnoresOutliers) {
  std::vector<ColourPair> pairs = pairs_with_gain(1.3, 200, 1.0, 4);
  // A third of the pairs are occluded or moved: the image shows something else.
  std::mt19937 rng(8);
  std::uniform_int_distribution<int> any(60, 240);
  for (size_t i = 0; i < pairs.size(); i += 3)
    for (int k = 0; k < 3; ++k) pairs[i].image[k] = static_cast<uint8_t>(any(rng));
  EXPECT_NEAR(exposure_gain(pairs), 1.3, 0.04);
}

TEST(ExposureGain, SkipsDarkAndSaturatedPairs) {
  std::vector<ColourPair> pairs = pairs_with_gain(1.25, 40, 0.5, 2);
  // Saturated and dark pairs with other ratios are skipped.
  // Counted, they would hold the median (150 of 240 pairs at a ratio of 1.85).
  for (int i = 0; i < 150; ++i) pairs.push_back({{255, 200, 100}, {100, 100, 100}});
  for (int i = 0; i < 50; ++i) pairs.push_back({{10, 10, 10}, {30, 30, 30}});
  EXPECT_NEAR(exposure_gain(pairs), 1.25, 0.03);
}

TEST(ExposureGain, IsOneWithTooFewPairsOrAnImplausibleGain) {
  ExposureGainOptions o;
  EXPECT_EQ(exposure_gain({}, o), 1.0);
  EXPECT_EQ(exposure_gain(pairs_with_gain(1.3, o.min_samples - 1, 0.0, 1), o), 1.0);
  EXPECT_NE(exposure_gain(pairs_with_gain(1.3, o.min_samples, 0.0, 1), o), 1.0);
  // A gain beyond max_gain: the view changed, not the exposure.
  EXPECT_EQ(exposure_gain(pairs_with_gain(2.0, 300, 0.0, 1), o), 1.0);
  EXPECT_EQ(exposure_gain(pairs_with_gain(0.4, 300, 0.0, 1), o), 1.0);
  o.max_gain = 2.5;
  EXPECT_NEAR(exposure_gain(pairs_with_gain(2.0, 300, 0.0, 1), o), 2.0, 0.05);
}

}  // namespace
}  // namespace seamesh
