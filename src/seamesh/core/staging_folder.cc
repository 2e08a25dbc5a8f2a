#include "seamesh/core/staging_folder.h"

#include <fmt/format.h>
#include <unistd.h>

#include <filesystem>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"

namespace fs = std::filesystem;

namespace seamesh {

StagingFolder::StagingFolder(const std::string& target) {
  fs::path t = fs::weakly_canonical(fs::absolute(target));
  if (t.filename().empty()) t = t.parent_path();  // "out/"
  target_ = t.string();
  path_ = (t.parent_path() / fmt::format(".{}.partial-{}", t.filename().string(), (long)::getpid())).string();
  std::error_code ec;
  fs::remove_all(path_, ec);
  ensure_directory(path_);
}

StagingFolder::~StagingFolder() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(path_, ec);
}

void StagingFolder::commit() {
  if (committed_) return;
  std::error_code ec;
  if (!fs::exists(target_, ec)) {
    fs::rename(path_, target_, ec);
    if (ec) throw IoError(fmt::format("cannot move '{}' to '{}': {}", path_, target_, ec.message()));
  } else {
    commit_staged_files(path_, target_);
  }
  committed_ = true;
}

}  // namespace seamesh
