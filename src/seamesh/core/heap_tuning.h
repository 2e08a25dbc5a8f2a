#pragma once
// The heap, for frames and for the loop closer's solves. Frame-sized buffers
// (a few MB per image) come from the heap and are reused, instead of being
// mapped fresh for every frame and page-faulted in again. Built with jemalloc
// (SEAMESH_WITH_JEMALLOC), that is its default; with glibc's malloc it is
// set up here.
#include <optional>

namespace seamesh {

// Called once by each program's main(). jemalloc: nothing to set. glibc:
// raises the mmap and trim thresholds, one heap arena for all threads (the
// pipeline's stages free each other's frames, and every further arena would
// keep freed frames of its own), and no fastbins (a free is merged with its
// neighbours by the thread that frees it, not later, all at once, by
// whichever thread next asks for a larger block: often the tracker, after a
// global BA freed its hundreds of thousands of small blocks).
void keep_frame_buffers_in_heap();

// Moves the calling thread's allocations to a heap arena of its own (one
// arena, created at the first call, shared by every thread that calls this):
// for a big, short job beside the tracker (the loop closer's solves), whose
// set-up and tear-down must not hold the tracker's arena lock or take its
// free memory. Memory allocated before the call stays where it is and is
// freed to its own arena. Returns false where the allocator has no such
// control (glibc fixes its arenas' number at the first thread's first
// allocation and assigns them itself).
bool use_own_heap_arena();

// The calling thread's heap arena (jemalloc's index); none with glibc.
std::optional<unsigned> heap_arena_of_this_thread();

}  // namespace seamesh
