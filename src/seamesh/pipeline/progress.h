#pragma once
// A progress line for long commands (run, track, map, degrade, enhance,
// eval image): done/total, rate and ETA, on stderr. On a terminal one line is
// rewritten in place; otherwise a plain log line now and then. Nothing with
// -q (the log level above info). Thread-compatible: call from one thread.
#include <chrono>
#include <cstddef>
#include <string>

namespace seamesh {

// "eval image 12/90  3.4 frames/s  ETA 0:23  DETAIL": total 0 means not
// known (no ETA); `unit` names what is counted; an empty detail is left out.
std::string format_progress(const std::string& label, size_t done, size_t total, double elapsed_s,
                            const std::string& unit, const std::string& detail);
// Seconds as "M:SS", or "H:MM:SS" from an hour; "?" for a negative or
// non-finite value.
std::string format_eta(double seconds);

class Progress {
 public:
  Progress(std::string label, size_t total, std::string unit = "frames");
  ~Progress();  // finish()
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  // Reports `done` of the total; printed at most every 0.2 s on a terminal,
  // every 10 s otherwise, and always for the last item.
  void update(size_t done, const std::string& detail = "");
  // Ends the terminal line (once); the next output starts on a fresh line.
  void finish();

 private:
  std::string label_, unit_;
  size_t total_;
  bool tty_, enabled_, open_line_ = false, finished_ = false;
  std::chrono::steady_clock::time_point start_, last_print_;
  bool printed_ = false;
};

}  // namespace seamesh
