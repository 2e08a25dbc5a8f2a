#include "seamesh/core/stats.h"

#include <gtest/gtest.h>

#include "seamesh/core/timer.h"

namespace seamesh {
namespace {

TEST(Median, OddSizeIsTheMiddleValue) { EXPECT_DOUBLE_EQ(median({1.0, 2.0, 7.0}), 2.0); }

TEST(Median, EvenSizeIsTheMeanOfTheTwoMiddleValues) {
  EXPECT_DOUBLE_EQ(median({1.0, 2.0, 4.0, 10.0}), 3.0);
  EXPECT_DOUBLE_EQ(median({5.0, 6.0}), 5.5);
}

TEST(Median, UnsortedInputIsSortedFirst) {
  EXPECT_DOUBLE_EQ(median({9.0, -1.0, 3.0, 0.5, 7.0}), 3.0);
  EXPECT_DOUBLE_EQ(median({4.0, 10.0, 1.0, 2.0}), 3.0);
}

TEST(Median, OneValueIsThatValue) { EXPECT_DOUBLE_EQ(median({-2.5}), -2.5); }

TEST(Median, EmptyIsZero) { EXPECT_DOUBLE_EQ(median({}), 0.0); }

TEST(Quantile, EndpointsAreTheExtremes) {
  const std::vector<double> v = {3.0, -4.0, 8.0, 1.0};
  EXPECT_DOUBLE_EQ(quantile(v, 0.0), -4.0);
  EXPECT_DOUBLE_EQ(quantile(v, 1.0), 8.0);
}

TEST(Quantile, InterpolatesLinearlyBetweenOrderStatistics) {
  // numpy.quantile([0, 10, 20, 30, 40], q): position q * (n - 1) between ranks.
  const std::vector<double> v = {40.0, 0.0, 30.0, 10.0, 20.0};
  EXPECT_DOUBLE_EQ(quantile(v, 0.25), 10.0);
  EXPECT_DOUBLE_EQ(quantile(v, 0.1), 4.0);
  EXPECT_DOUBLE_EQ(quantile(v, 0.99), 39.6);
  EXPECT_DOUBLE_EQ(quantile(v, 0.5), median(v));
}

TEST(Quantile, EmptyIsZeroAtEveryQ) {
  EXPECT_DOUBLE_EQ(quantile({}, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(quantile({}, 0.99), 0.0);
}

TEST(Quantile, LeavesTheCallersVectorAlone) {
  const std::vector<double> v = {3.0, 1.0, 2.0};
  quantile(v, 0.5);
  EXPECT_EQ(v, (std::vector<double>{3.0, 1.0, 2.0}));
}

void busy_work() {
  volatile double x = 0;
  for (int i = 0; i < 1000000; ++i) x = x + 1e-9 * i;
}

// Orderings only: tests never assert how long something takes.
TEST(CpuStopwatch, CountsTheThreadsWorkFromTheLastReset) {
  CpuStopwatch total, cpu;
  busy_work();
  const double first_ms = cpu.elapsed_ms();
  EXPECT_GT(first_ms, 0.0);
  EXPECT_GE(cpu.elapsed_ms(), first_ms);  // never runs backwards
  cpu.reset();
  busy_work();
  const double since_reset_ms = cpu.elapsed_ms();
  EXPECT_GT(since_reset_ms, 0.0);
  EXPECT_LE(since_reset_ms, total.elapsed_ms());  // started later, read earlier
}

}  // namespace
}  // namespace seamesh
