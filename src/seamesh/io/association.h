#pragma once
// One-to-one association of two stamp lists, as TUM's associate.py.
#include <cstddef>
#include <utility>
#include <vector>

namespace seamesh {

// Every pair (i, j) with |a[i] - b[j]| < max_dt_s is a candidate; candidates
// are taken greedily by increasing difference, each index used at most once
// (associate.py). The result is sorted by a's stamp. Inputs need not be sorted.
std::vector<std::pair<size_t, size_t>> associate_one_to_one(const std::vector<double>& a,
                                                            const std::vector<double>& b, double max_dt_s);

}  // namespace seamesh
