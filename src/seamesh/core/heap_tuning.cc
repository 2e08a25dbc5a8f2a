#include "seamesh/core/heap_tuning.h"

#include <cstdlib>  // defines __GLIBC__ on glibc
#if defined(SEAMESH_HAVE_JEMALLOC)
#include <jemalloc/jemalloc.h>
#elif defined(__GLIBC__)
#include <malloc.h>
#endif

namespace seamesh {

void keep_frame_buffers_in_heap() {
#if !defined(SEAMESH_HAVE_JEMALLOC) && defined(__GLIBC__)
  // glibc's largest mmap threshold (32 MB on 64-bit; mallopt refuses more):
  // above any VGA-to-HD frame buffer.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  mallopt(M_ARENA_MAX, 1);
  mallopt(M_MXFAST, 0);
#endif
}

bool use_own_heap_arena() {
#if defined(SEAMESH_HAVE_JEMALLOC)
  static const std::optional<unsigned> arena = []() -> std::optional<unsigned> {
    unsigned a = 0;
    size_t size = sizeof a;
    if (mallctl("arenas.create", &a, &size, nullptr, 0) != 0) return std::nullopt;
    return a;
  }();
  if (!arena) return false;
  unsigned a = *arena;
  return mallctl("thread.arena", nullptr, nullptr, &a, sizeof a) == 0;
#else
  return false;
#endif
}

std::optional<unsigned> heap_arena_of_this_thread() {
#if defined(SEAMESH_HAVE_JEMALLOC)
  unsigned a = 0;
  size_t size = sizeof a;
  if (mallctl("thread.arena", &a, &size, nullptr, 0) != 0) return std::nullopt;
  return a;
#else
  return std::nullopt;
#endif
}

}  // namespace seamesh
