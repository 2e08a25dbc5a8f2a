#include "seamesh/mapping/exposure.h"

#include <algorithm>

namespace seamesh {

double exposure_gain(const std::vector<ColourPair>& pairs, const ExposureGainOptions& o) {
  std::vector<double> r;
  r.reserve(pairs.size());
  for (const ColourPair& p : pairs) {
    const std::array<uint8_t, 3>& m = p.map;
    const std::array<uint8_t, 3>& c = p.image;
    const int sm = m[0] + m[1] + m[2], sc = c[0] + c[1] + c[2];
    const bool saturated = std::max({m[0], m[1], m[2], c[0], c[1], c[2]}) >= 250;
    if (sm < 60 || sc < 60 || saturated) continue;
    r.push_back(static_cast<double>(sm) / sc);
  }
  if (static_cast<int>(r.size()) < o.min_samples) return 1.0;
  std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
  const double g = r[r.size() / 2];
  return g >= 1.0 / o.max_gain && g <= o.max_gain ? g : 1.0;
}

}  // namespace seamesh
