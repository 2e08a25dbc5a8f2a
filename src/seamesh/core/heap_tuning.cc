#include "seamesh/core/heap_tuning.h"

#include <cstdlib>  // defines __GLIBC__ on glibc
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace seamesh {

void keep_frame_buffers_in_heap() {
#if defined(__GLIBC__)
  // glibc's largest mmap threshold (32 MB on 64-bit; mallopt refuses more):
  // above any VGA-to-HD frame buffer.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  mallopt(M_ARENA_MAX, 1);
#endif
}

// A thread takes its arena at its first allocation: a free one (left by a
// thread that ended), else a new one while there are fewer than M_ARENA_MAX.
OwnArenasForNewThreads::OwnArenasForNewThreads() {
#if defined(__GLIBC__)
  mallopt(M_ARENA_MAX, 2);
#endif
}

OwnArenasForNewThreads::~OwnArenasForNewThreads() {
#if defined(__GLIBC__)
  mallopt(M_ARENA_MAX, 1);
#endif
}

}  // namespace seamesh
