#include "seamesh/io/association.h"

#include <gtest/gtest.h>

namespace seamesh {
namespace {

TEST(Association, NearestOneToOneWithinWindow) {
  const std::vector<double> rgb = {0.00, 0.033, 0.066, 0.100, 0.500};
  const std::vector<double> depth = {0.005, 0.030, 0.070, 0.31};
  const auto m = associate_one_to_one(rgb, depth, 0.02);
  ASSERT_EQ(m.size(), 3u);  // 0.100 and 0.500 have no depth within 0.02
  EXPECT_EQ(m[0], std::make_pair(size_t(0), size_t(0)));
  EXPECT_EQ(m[1], std::make_pair(size_t(1), size_t(1)));
  EXPECT_EQ(m[2], std::make_pair(size_t(2), size_t(2)));
}

TEST(Association, EachStampUsedOnceGreedyByDifference) {
  // Two RGB stamps compete for one depth stamp: the closer one wins.
  const auto m = associate_one_to_one({1.000, 1.010}, {1.009}, 0.02);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].first, 1u);
}

TEST(Association, UnsortedInputAndDuplicates) {
  const auto m = associate_one_to_one({3.0, 1.0, 2.0, 2.0}, {2.001, 0.999, 3.002}, 0.01);
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m[0].first, 1u);  // sorted by a's stamp
  EXPECT_EQ(m[0].second, 1u);
  EXPECT_EQ(m[2].first, 0u);
  EXPECT_EQ(m[2].second, 2u);
}

}  // namespace
}  // namespace seamesh
