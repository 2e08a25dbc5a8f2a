#pragma once
// Per-thread CPU priority for the real-time stages: a thread whose work can
// wait (meshing, local mapping) yields the CPU to the one a vehicle waits on
// (tracking) when the cores are busy.

namespace seamesh {

// How the real-time mode's background threads (frame decoding, meshing, loop
// closing, the background jobs) give way to enhancement and tracking.
enum class BackgroundPriority {
  // Linux's SCHED_IDLE: they run on the cores the other threads leave, and a
  // waking tracker usually takes the core from them at once (the kernel's
  // fair share can still hold it back for a slice).
  kIdle,
  // Nice levels only. The scheduler lets a niced thread finish its slice, so
  // a waking tracker waits a few ms behind it more often.
  kNice,
};

// Raises the calling thread's nice value by `increment` (0-19; higher yields
// more). Linux sets nice per thread. Best effort: returns false, changing
// nothing, where the system refuses.
bool lower_this_thread_priority(int increment);

// Makes the calling thread a background thread: kIdle sets SCHED_IDLE (nice
// 19 where the system refuses it); kNice raises its nice value by
// `nice_levels`. Threads it starts later inherit it. Best effort: returns
// false where nothing could be changed.
bool make_this_thread_background(BackgroundPriority how, int nice_levels);

// The calling thread under the real-time policy SCHED_FIFO at `priority`
// (1-99) for the object's lifetime, then back to its policy before: it takes
// a core from every normal and background thread at once. Needs CAP_SYS_NICE
// or an RLIMIT_RTPRIO (ulimit -r) of at least `priority`; where the system
// refuses, or `priority` is 0, nothing changes and active() is false.
class ScopedRealtimePriority {
 public:
  explicit ScopedRealtimePriority(int priority);
  ~ScopedRealtimePriority();
  ScopedRealtimePriority(const ScopedRealtimePriority&) = delete;
  ScopedRealtimePriority& operator=(const ScopedRealtimePriority&) = delete;
  bool active() const { return active_; }

 private:
  bool active_ = false;
  int old_policy_ = 0;
  int old_priority_ = 0;
};

// The time the calling thread has been runnable but waiting for a core, ms
// (Linux's /proc/thread-self/schedstat); only differences between two calls
// mean anything. 0 where the system does not report it.
double this_thread_core_wait_ms();

// Names the calling thread as top -H, perf and gdb show it (Linux keeps the
// first 15 characters). Best effort.
void name_this_thread(const char* name);

}  // namespace seamesh
