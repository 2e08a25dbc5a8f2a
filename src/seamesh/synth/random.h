#pragma once
// Deterministic randomness for the synthetic scene: a SplitMix64 generator
// and hashed value noise. Written out (rather than std:: distributions, whose
// algorithms differ between standard libraries) so that a seed gives the same
// scene on every platform.
#include <cmath>
#include <cstdint>

namespace seamesh::synth {

// SplitMix64 (Steele, Lea, Flood 2014): tiny, fast, passes BigCrush.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return (double)(next() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n).
  int index(int n) { return (int)(uniform() * n); }
  // Standard normal (Box-Muller, one value per call).
  double normal() {
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  // An independent generator for a sub-task, so adding draws to one part of
  // the scene does not change the others.
  Rng fork(uint64_t tag) { return Rng(mix(state_ ^ mix(tag + 0x632BE59BD9B4E019ull))); }

  static uint64_t mix(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

 private:
  uint64_t state_;
};

// Lattice value in [-1, 1] at integer (ix, iy) for `seed`.
inline double lattice2(int64_t ix, int64_t iy, uint64_t seed) {
  const uint64_t h = Rng::mix(seed ^ Rng::mix((uint64_t)ix * 0x9E3779B97F4A7C15ull + (uint64_t)iy * 0xC2B2AE3D27D4EB4Full));
  return (double)(h >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}
inline double lattice3(int64_t ix, int64_t iy, int64_t iz, uint64_t seed) {
  return lattice2(ix, iy * 0x1F3D5B79 + iz * 0x27D4EB2F, seed);
}

// Quintic fade: C2-continuous value noise, so the relief (and the camera that
// follows it) has continuous slope and curvature.
inline double fade(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }

// Smooth value noise in [-1, 1] with unit lattice spacing.
inline double value_noise2(double x, double y, uint64_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const int64_t ix = (int64_t)fx, iy = (int64_t)fy;
  const double tx = fade(x - fx), ty = fade(y - fy);
  const double a = lattice2(ix, iy, seed), b = lattice2(ix + 1, iy, seed);
  const double c = lattice2(ix, iy + 1, seed), d = lattice2(ix + 1, iy + 1, seed);
  return (a + tx * (b - a)) + ty * ((c + tx * (d - c)) - (a + tx * (b - a)));
}

inline double value_noise3(double x, double y, double z, uint64_t seed) {
  const double fz = std::floor(z);
  const int64_t iz = (int64_t)fz;
  const double tz = fade(z - fz);
  // Two 2-D slices blended along z (cheaper than a full trilinear lattice and as smooth).
  const double a = value_noise2(x, y, Rng::mix(seed + (uint64_t)iz));
  const double b = value_noise2(x, y, Rng::mix(seed + (uint64_t)(iz + 1)));
  return a + tz * (b - a);
}

}  // namespace seamesh::synth
