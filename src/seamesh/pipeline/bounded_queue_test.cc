#include "seamesh/pipeline/bounded_queue.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

namespace seamesh {
namespace {

TEST(BoundedQueue, FullQueueDropsTheOldestAndHandsItBack) {
  BoundedQueue<int> q(2);
  EXPECT_FALSE(q.push(1));
  EXPECT_FALSE(q.push(2));
  const auto dropped = q.push(3);
  ASSERT_TRUE(dropped);
  EXPECT_EQ(*dropped, 1);
  EXPECT_EQ(q.size(), 2u);
  EXPECT_EQ(*q.pop(), 2);
  EXPECT_EQ(*q.pop(), 3);
}

// Odd items stand for keyframes: never dropped, queued over the capacity.
TEST(BoundedQueue, ItemsThatMayNotBeDroppedAreKept) {
  BoundedQueue<int> q(2, [](const int& i) { return i % 2 == 0; });
  q.push(1);
  q.push(2);
  auto d = q.push(3);  // full: the oldest droppable (2) goes
  ASSERT_TRUE(d);
  EXPECT_EQ(*d, 2);
  d = q.push(5);  // full of keepers: 5 is queued over the capacity
  EXPECT_FALSE(d);
  EXPECT_EQ(q.size(), 3u);
  d = q.push(4);  // full of keepers and 4 may be dropped: 4 itself is handed back
  ASSERT_TRUE(d);
  EXPECT_EQ(*d, 4);
  q.close();
  std::vector<int> out;
  while (auto i = q.pop()) out.push_back(*i);
  EXPECT_EQ(out, (std::vector<int>{1, 3, 5}));
}

TEST(BoundedQueue, PushWaitBlocksWhileFullAndCloseReleasesIt) {
  BoundedQueue<int> q(1);
  ASSERT_TRUE(q.push_wait(1));
  std::atomic<bool> pushed{false};
  std::thread t([&] {
    pushed = q.push_wait(2);
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(pushed.load());  // still waiting: nothing was dropped
  EXPECT_EQ(*q.pop(), 1);
  t.join();
  EXPECT_TRUE(pushed.load());
  EXPECT_EQ(*q.pop(), 2);

  ASSERT_TRUE(q.push_wait(3));
  std::thread u([&] { pushed = q.push_wait(4); });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  q.close();
  u.join();
  EXPECT_FALSE(pushed.load());  // closed: refused, not queued
  EXPECT_EQ(*q.pop(), 3);
  EXPECT_FALSE(q.pop());
}

}  // namespace
}  // namespace seamesh
