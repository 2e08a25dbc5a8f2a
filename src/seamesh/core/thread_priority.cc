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
#include <mutex>
#include <set>

namespace seamesh {

bool lower_this_thread_priority(int increment) {
  if (increment <= 0) return true;
  const id_t tid = static_cast<id_t>(syscall(SYS_gettid));
  errno = 0;
  const int now = getpriority(PRIO_PROCESS, tid);
  if (now == -1 && errno != 0) return false;
  return setpriority(PRIO_PROCESS, tid, now + increment) == 0;
}

namespace {

std::mutex& registry_mutex() {
  static std::mutex m;
  return m;
}
std::set<pid_t>& registry() {
  static std::set<pid_t> tids;
  return tids;
}

// Leaves the registry when its thread exits.
struct Registration {
  pid_t tid = 0;
  ~Registration() {
    if (tid == 0) return;
    std::lock_guard<std::mutex> lock(registry_mutex());
    registry().erase(tid);
  }
};

}  // namespace

void register_background_thread() {
  thread_local Registration r;
  if (r.tid != 0) return;
  r.tid = static_cast<pid_t>(syscall(SYS_gettid));
  std::lock_guard<std::mutex> lock(registry_mutex());
  registry().insert(r.tid);
}

int raise_background_threads() {
  std::lock_guard<std::mutex> lock(registry_mutex());
  int raised = 0;
  for (const pid_t tid : registry()) {
    sched_param param{};
    param.sched_priority = 0;
    // Per thread on Linux: the tid names one thread.
    const bool policy = sched_setscheduler(tid, SCHED_OTHER, &param) == 0;
    const bool nice = setpriority(PRIO_PROCESS, static_cast<id_t>(tid), 0) == 0;
    raised += policy || nice;
  }
  return raised;
}

bool make_this_thread_background(BackgroundPriority how, int nice_levels) {
  register_background_thread();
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
