#include "seamesh/core/thread_priority.h"

#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>

namespace seamesh {

bool lower_this_thread_priority(int increment) {
  if (increment <= 0) return true;
  const id_t tid = static_cast<id_t>(syscall(SYS_gettid));
  errno = 0;
  const int now = getpriority(PRIO_PROCESS, tid);
  if (now == -1 && errno != 0) return false;
  return setpriority(PRIO_PROCESS, tid, now + increment) == 0;
}

bool make_this_thread_background(BackgroundPriority how, int nice_levels) {
  if (how == BackgroundPriority::kNice) return lower_this_thread_priority(nice_levels);
#ifdef SCHED_IDLE
  sched_param param{};
  param.sched_priority = 0;
  if (pthread_setschedparam(pthread_self(), SCHED_IDLE, &param) == 0) return true;
#endif
  return lower_this_thread_priority(19);
}

ScopedRealtimePriority::ScopedRealtimePriority(int priority) {
  if (priority <= 0) return;
  sched_param old{};
  if (pthread_getschedparam(pthread_self(), &old_policy_, &old) != 0) return;
  old_priority_ = old.sched_priority;
  sched_param param{};
  param.sched_priority = priority;
  active_ = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param) == 0;
}

ScopedRealtimePriority::~ScopedRealtimePriority() {
  if (!active_) return;
  sched_param old{};
  old.sched_priority = old_priority_;
  pthread_setschedparam(pthread_self(), old_policy_, &old);
}

double this_thread_core_wait_ms() {
  // Opened once per thread: /proc/thread-self names the thread that opens it.
  thread_local const int fd = open("/proc/thread-self/schedstat", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return 0;
  char text[128];
  const ssize_t n = pread(fd, text, sizeof text - 1, 0);
  if (n <= 0) return 0;
  text[n] = '\0';
  unsigned long long on_cpu_ns = 0, waiting_ns = 0;  // the first two fields
  if (std::sscanf(text, "%llu %llu", &on_cpu_ns, &waiting_ns) != 2) return 0;
  return waiting_ns * 1e-6;
}

void name_this_thread(const char* name) { prctl(PR_SET_NAME, name, 0, 0, 0); }

}  // namespace seamesh
