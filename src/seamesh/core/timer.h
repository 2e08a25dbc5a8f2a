#pragma once
#include <time.h>

#include <chrono>

namespace seamesh {

// Wall-clock stopwatch in milliseconds (steady clock).
class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  void reset() { start_ = std::chrono::steady_clock::now(); }
  double elapsed_ms() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

// CPU time of the calling thread in milliseconds (CLOCK_THREAD_CPUTIME_ID)
// since construction or reset(): a per-frame cost without the time the thread
// waits for a core on a loaded machine. Read it on the thread that started it.
class CpuStopwatch {
 public:
  CpuStopwatch() : start_ms_(thread_cpu_ms()) {}
  void reset() { start_ms_ = thread_cpu_ms(); }
  double elapsed_ms() const { return thread_cpu_ms() - start_ms_; }

  // The calling thread's CPU time; only differences between two calls mean anything.
  static double thread_cpu_ms() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
  }

 private:
  double start_ms_;
};

}  // namespace seamesh
