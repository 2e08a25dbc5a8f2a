#include "seamesh/core/atomic_file.h"

#include <fmt/format.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <utility>
#include <vector>

#include "seamesh/core/error.h"
#include "seamesh/core/output_commit.h"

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

void commit_staged_files(const std::string& staging, const std::string& dir) {
  // Everything that can fail slowly (listing, creating folders) before the
  // commit; inside it only renames.
  std::vector<std::pair<fs::path, fs::path>> moves;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(staging, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    const fs::path rel = fs::relative(it->path(), staging);
    if (it->is_directory()) ensure_directory((fs::path(dir) / rel).string());
    else moves.emplace_back(it->path(), fs::path(dir) / rel);
  }
  if (ec) throw IoError(fmt::format("cannot list the staged outputs in '{}': {}", staging, ec.message()));
  {
    OutputCommit commit;
    for (const auto& [from, to] : moves) {
      fs::rename(from, to, ec);
      if (ec) throw IoError(fmt::format("cannot move '{}' to '{}': {}", from.string(), to.string(), ec.message()));
    }
  }
  fs::remove_all(staging, ec);
}

}  // namespace seamesh
