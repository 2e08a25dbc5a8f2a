#include "seamesh/core/atomic_file.h"

#include <fmt/format.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "seamesh/core/error.h"

namespace fs = std::filesystem;

namespace seamesh {

void write_atomic_with(const std::string& path, const std::function<void(const std::string&)>& writer) {
  const fs::path target(path);
  if (target.has_parent_path()) ensure_directory(target.parent_path().string());
  const std::string tmp = fmt::format("{}.tmp.{}", path, (long)::getpid());
  try {
    writer(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw IoError(fmt::format("cannot write '{}': {}", path, ec.message()));
  }
}

void write_file_atomic(const std::string& path, const std::string& contents) {
  write_atomic_with(path, [&](const std::string& tmp) {
    std::ofstream f(tmp, std::ios::binary);
    if (!f) throw IoError(fmt::format("cannot open '{}' for writing", tmp));
    f.write(contents.data(), (std::streamsize)contents.size());
    f.close();
    if (!f) throw IoError(fmt::format("cannot write '{}' (disk full?)", tmp));
  });
}

void ensure_directory(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw IoError(fmt::format("cannot create directory '{}': {}", dir, ec.message()));
}

}  // namespace seamesh
