#pragma once
// Per-thread CPU priority for the real-time stages: a thread whose work can
// wait (meshing, local mapping) yields the CPU to the one a vehicle waits on
// (tracking) when the cores are busy.

namespace seamesh {

// Raises the calling thread's nice value by `increment` (0-19; higher yields
// more). Linux sets nice per thread. Best effort: returns false, changing
// nothing, where the system refuses.
bool lower_this_thread_priority(int increment);

}  // namespace seamesh
