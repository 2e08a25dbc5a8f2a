#include "seamesh/pipeline/progress.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace seamesh {

std::string format_eta(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  if (s >= 3600) return fmt::format("{}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60);
  return fmt::format("{}:{:02}", s / 60, s % 60);
}

std::string format_progress(const std::string& label, size_t done, size_t total, double elapsed_s,
                            const std::string& unit, const std::string& detail) {
  const double rate = elapsed_s > 0 ? done / elapsed_s : 0.0;
  std::string line = total ? fmt::format("{} {}/{}", label, done, total) : fmt::format("{} {}", label, done);
  line += fmt::format("  {:.1f} {}/s", rate, unit);
  if (total) {
    const double eta = done >= total ? 0.0 : rate > 0 ? (total - done) / rate : -1.0;
    line += "  ETA " + format_eta(eta);
  }
  if (!detail.empty()) line += "  " + detail;
  return line;
}

Progress::Progress(std::string label, size_t total, std::string unit)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total),
      tty_(::isatty(STDERR_FILENO) != 0),
      enabled_(spdlog::should_log(spdlog::level::info)),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

Progress::~Progress() { finish(); }

void Progress::update(size_t done, const std::string& detail) {
  if (!enabled_ || finished_) return;
  const auto now = std::chrono::steady_clock::now();
  const bool last = total_ && done >= total_;
  const auto every = tty_ ? std::chrono::milliseconds(200) : std::chrono::milliseconds(10000);
  if (!last && printed_ && now - last_print_ < every) return;
  if (!last && !printed_ && now - start_ < every) return;  // a short command prints nothing but its end
  printed_ = true;
  last_print_ = now;
  const double elapsed_s = std::chrono::duration<double>(now - start_).count();
  const std::string line = format_progress(label_, done, total_, elapsed_s, unit_, detail);
  if (tty_) {
    fmt::print(stderr, "\r{:<100}", line);
    std::fflush(stderr);
    open_line_ = true;
  } else {
    spdlog::info("{}", line);
  }
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (open_line_) fmt::print(stderr, "\n");
}

}  // namespace seamesh
