#pragma once
// Order statistics of a sample: the one definition that benches, reports and
// evaluations share.
#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

namespace seamesh {

// The q-quantile (q in [0, 1]) of v, linear between order statistics
// (numpy's default): q = 0 is the smallest value, q = 1 the largest.
// Returns 0 for an empty v; callers for whom no value is not 0 check
// v.empty() first.
inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double x = q * (v.size() - 1);
  const size_t i = static_cast<size_t>(x);
  return i + 1 < v.size() ? v[i] + (x - i) * (v[i + 1] - v[i]) : v.back();
}

// The middle value, or the mean of the two middle ones; 0 for an empty v.
inline double median(std::vector<double> v) { return quantile(std::move(v), 0.5); }

}  // namespace seamesh
