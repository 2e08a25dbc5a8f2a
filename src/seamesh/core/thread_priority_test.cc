#include "seamesh/core/thread_priority.h"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

namespace seamesh {
namespace {

// The kernel's policy of the calling thread (glibc's pthread_getschedparam
// returns what pthread_setschedparam last set, not a change made by tid).
int this_thread_policy() { return sched_getscheduler(0); }

int this_thread_nice() { return getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid))); }

// Each case runs on a thread of its own: the changes cannot be undone without privileges.
template <class F>
void on_new_thread(F f) {
  std::thread t(f);
  t.join();
}

TEST(ThreadPriority, IdleMakesTheThreadAnIdleThreadAndItsChildrenInheritIt) {
  on_new_thread([] {
    ASSERT_EQ(this_thread_policy(), SCHED_OTHER);
    ASSERT_TRUE(make_this_thread_background(BackgroundPriority::kIdle, 0));
    if (this_thread_policy() != SCHED_IDLE) {
      EXPECT_EQ(this_thread_nice(), 19);  // the fallback
      GTEST_SKIP() << "this system refuses SCHED_IDLE";
    }
    int child = -1;
    on_new_thread([&] { child = this_thread_policy(); });
    EXPECT_EQ(child, SCHED_IDLE);
  });
}

TEST(ThreadPriority, NiceRaisesTheNiceValueAndKeepsThePolicy) {
  on_new_thread([] {
    const int before = this_thread_nice();
    if (before > 9) GTEST_SKIP() << "this test runs at nice " << before;
    ASSERT_TRUE(make_this_thread_background(BackgroundPriority::kNice, 10));
    EXPECT_EQ(this_thread_nice(), before + 10);
    EXPECT_EQ(this_thread_policy(), SCHED_OTHER);
  });
}

// The end of a real-time run: a thread made background (SCHED_IDLE, then
// nice 5 as well) is raised back to SCHED_OTHER at nice 0 while it runs;
// once it has exited it is no longer raised.
TEST(ThreadPriority, BackgroundThreadsAreRaisedBackToNormalAndLeaveTheRegistryWhenTheyExit) {
  std::atomic<int> stage{0};
  int policy_before = -1, policy_after = -1, nice_after = -1;
  std::thread t([&] {
    make_this_thread_background(BackgroundPriority::kIdle, 0);
    lower_this_thread_priority(5);
    policy_before = this_thread_policy();
    stage = 1;
    while (stage.load() != 2) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    policy_after = this_thread_policy();
    nice_after = this_thread_nice();
  });
  while (stage.load() != 1) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const int raised = raise_background_threads();
  stage = 2;
  t.join();
  if (policy_before != SCHED_IDLE) GTEST_SKIP() << "this system refuses SCHED_IDLE";
  if (raised == 0) GTEST_SKIP() << "leaving SCHED_IDLE needs privileges here (CAP_SYS_NICE or RLIMIT_NICE)";
  EXPECT_EQ(raised, 1);
  EXPECT_EQ(policy_after, SCHED_OTHER);
  EXPECT_EQ(nice_after, 0);
  EXPECT_EQ(raise_background_threads(), 0);  // it has exited
}

TEST(ThreadPriority, RealtimeScopeRestoresThePolicyBefore) {
  on_new_thread([] {
    {
      const ScopedRealtimePriority off(0);
      EXPECT_FALSE(off.active());
      EXPECT_EQ(this_thread_policy(), SCHED_OTHER);
    }
    {
      const ScopedRealtimePriority rt(1);
      // Refused without root, CAP_SYS_NICE or ulimit -r: then nothing changed.
      EXPECT_EQ(this_thread_policy(), rt.active() ? SCHED_FIFO : SCHED_OTHER);
    }
    EXPECT_EQ(this_thread_policy(), SCHED_OTHER);
  });
}

TEST(ThreadPriority, NamedThreadShowsItsNameInProc) {
  on_new_thread([] {
    name_this_thread("sm-test-name-longer-than-15");
    std::ifstream f("/proc/thread-self/comm");
    std::string name;
    std::getline(f, name);
    EXPECT_EQ(name, "sm-test-name-lo");  // Linux keeps 15 characters
  });
}

TEST(ThreadPriority, CoreWaitGrowsWhenMoreThreadsSpinThanThereAreCores) {
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const double before = this_thread_core_wait_ms();
  std::vector<std::thread> spinners;
  std::atomic<bool> stop{false};
  for (unsigned i = 0; i < 2 * cores; ++i)
    spinners.emplace_back([&] {
      while (!stop.load()) {
      }
    });
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(300);
  while (std::chrono::steady_clock::now() < end) {
  }
  stop = true;
  for (auto& t : spinners) t.join();
  const double after = this_thread_core_wait_ms();
  if (before == 0 && after == 0) GTEST_SKIP() << "this system does not report run-queue waits";
  // With three runnable threads per core, this one waited for a core most of the 300 ms.
  EXPECT_GT(after - before, 50.0);
}

}  // namespace
}  // namespace seamesh
