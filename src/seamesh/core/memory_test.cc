#include "seamesh/core/memory.h"

#include <gtest/gtest.h>

#include <cstring>
#include <vector>

namespace seamesh {
namespace {

TEST(Memory, ResidentSetFollowsATouchedAllocation) {
  const double before = resident_set_mb();
  ASSERT_GT(before, 0.0) << "/proc/self/statm unreadable";
  std::vector<char> block(64u << 20);
  std::memset(block.data(), 1, block.size());  // touch every page so it is resident
  const double during = resident_set_mb();
  EXPECT_GT(during, before + 48.0);
  EXPECT_GE(peak_resident_set_mb(), during - 1.0);
  EXPECT_EQ(block[block.size() / 2], 1);
}

}  // namespace
}  // namespace seamesh
