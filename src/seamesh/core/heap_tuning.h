#pragma once
// Frame-sized buffers (a few MB per image) come from glibc's heap and are
// reused, instead of being mapped fresh for every frame and page-faulted in
// again: every frame allocates and frees its decoded images, and a fresh
// mapping costs a page fault per 4 KB. Called once by each program's main().
namespace seamesh {

// Raises glibc's mmap and trim thresholds (no-op elsewhere). Peak memory is
// unchanged; memory freed stays with the process for the next frame. One
// heap arena for all threads: the pipeline's stages free each other's
// frames, and every further arena would keep freed frames of its own
// (small allocations still come from each thread's cache, without the lock).
void keep_frame_buffers_in_heap();

// While one lives, threads that start then get heap arenas of their own, not
// the one every other thread shares: for a big, short job (the global BA)
// whose many small allocations, interleaved with the tracker's in the shared
// arena and freed all at once, slow down the tracker's next frame.
// No-op off glibc.
class OwnArenasForNewThreads {
 public:
  OwnArenasForNewThreads();
  ~OwnArenasForNewThreads();
  OwnArenasForNewThreads(const OwnArenasForNewThreads&) = delete;
  OwnArenasForNewThreads& operator=(const OwnArenasForNewThreads&) = delete;
};

}  // namespace seamesh
