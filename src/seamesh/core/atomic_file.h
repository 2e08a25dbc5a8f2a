#pragma once
// Atomic file writing: write to a temporary file beside the target, then
// rename over it, so a crash or Ctrl-C never leaves a half-written output.
#include <functional>
#include <string>

namespace seamesh {

// Writes `contents` to `path` atomically. Throws IoError naming the path.
void write_file_atomic(const std::string& path, const std::string& contents);

// Calls `writer(tmp_path)` to produce the file, then renames it to `path`.
// If the writer throws, the temporary is removed and `path` is untouched.
void write_atomic_with(const std::string& path, const std::function<void(const std::string& tmp_path)>& writer);

// Creates `dir` and its parents. Throws IoError.
void ensure_directory(const std::string& dir);

// Moves every file under `staging` (sub-folders kept) into `dir`, replacing
// files of the same name, then removes `staging`: a set of outputs written
// in full beside the folder takes its place in one burst of renames, inside
// an OutputCommit, so a signal never leaves half of an old set and half of a
// new one. `staging` must be on the same file system (beside `dir`).
// Throws IoError naming the file.
void commit_staged_files(const std::string& staging, const std::string& dir);

}  // namespace seamesh
