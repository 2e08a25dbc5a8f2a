#pragma once
// The process's memory use, for the per-frame RSS column of timings.csv and
// the long-dive benchmark (Linux /proc; 0 where it cannot be read).

namespace seamesh {

// Resident set size now, MB (2^20 bytes).
double resident_set_mb();
// Peak resident set size since the process started (VmHWM), MB.
double peak_resident_set_mb();

}  // namespace seamesh
