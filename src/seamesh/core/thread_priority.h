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
// false where nothing could be changed. The thread is registered for
// raise_background_threads until it exits.
bool make_this_thread_background(BackgroundPriority how, int nice_levels);

// Registers the calling thread, until it exits, as one that
// raise_background_threads returns to normal priority (a thread that
// inherited a background priority or lowered its own).
void register_background_thread();

// Every registered thread still running back to SCHED_OTHER at nice 0, for
// a shutdown that must not wait on busy cores: beside normal-priority work a
// SCHED_IDLE thread gets almost no CPU time. Best effort: leaving SCHED_IDLE
// or lowering a nice value needs root, CAP_SYS_NICE or RLIMIT_NICE. Returns
// the number of threads raised.
int raise_background_threads();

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
