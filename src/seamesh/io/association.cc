#include "seamesh/io/association.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>

namespace seamesh {

std::vector<std::pair<size_t, size_t>> associate_one_to_one(const std::vector<double>& a,
                                                            const std::vector<double>& b, double max_dt_s) {
  // Sort b once so each a only scans the b within the window: O((n + m) log m + candidates).
  std::vector<size_t> order_b(b.size());
  std::iota(order_b.begin(), order_b.end(), 0);
  std::sort(order_b.begin(), order_b.end(), [&](size_t x, size_t y) { return b[x] < b[y]; });
  std::vector<double> sorted_b(b.size());
  for (size_t k = 0; k < b.size(); ++k) sorted_b[k] = b[order_b[k]];

  std::vector<std::tuple<double, size_t, size_t>> candidates;
  for (size_t i = 0; i < a.size(); ++i) {
    auto lo = std::lower_bound(sorted_b.begin(), sorted_b.end(), a[i] - max_dt_s);
    for (auto it = lo; it != sorted_b.end() && *it <= a[i] + max_dt_s; ++it) {
      const double d = std::abs(a[i] - *it);
      if (d < max_dt_s) candidates.emplace_back(d, i, order_b[it - sorted_b.begin()]);
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<char> used_a(a.size(), 0), used_b(b.size(), 0);
  std::vector<std::pair<size_t, size_t>> out;
  for (const auto& [d, i, j] : candidates) {
    if (used_a[i] || used_b[j]) continue;
    used_a[i] = used_b[j] = 1;
    out.emplace_back(i, j);
  }
  std::sort(out.begin(), out.end(), [&](const auto& x, const auto& y) { return a[x.first] < a[y.first]; });
  return out;
}

}  // namespace seamesh
