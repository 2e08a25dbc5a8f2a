#pragma once
// Where a set of outputs is built in full before it takes the place of its
// folder: a hidden sibling of the folder (".<name>.partial-<pid>", so that
// the commit is renames on one file system), removed by the destructor
// unless commit() moved its files in. A failure, or a stop on a signal,
// before commit() leaves the folder as it was.
#include <string>

namespace seamesh {

class StagingFolder {
 public:
  // `target`: the folder the files are for (it need not exist yet). Creates
  // the staging folder, after removing one left by a killed run of the same
  // pid. Throws IoError naming the folder.
  explicit StagingFolder(const std::string& target);
  ~StagingFolder();
  StagingFolder(const StagingFolder&) = delete;
  StagingFolder& operator=(const StagingFolder&) = delete;

  const std::string& path() const { return path_; }
  // The target, absolute, with links resolved.
  const std::string& target() const { return target_; }
  // A missing target becomes the staging folder by one rename. An existing
  // one keeps its other files, and each staged file replaces its namesake
  // (commit_staged_files). Throws IoError naming the file.
  void commit();

 private:
  std::string target_, path_;
  bool committed_ = false;
};

}  // namespace seamesh
