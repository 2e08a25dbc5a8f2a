#pragma once
// Moving a set of finished output files into place, safe from a signal that
// ends the process: while an OutputCommit is alive, a signal handler that
// wants to exit asks for the exit (request_exit_after_commit) instead of
// exiting, and the exit happens when the last commit ends. So the files an
// output folder holds are always one consistent set.

namespace seamesh {

class OutputCommit {
 public:
  // Exits at once, with the requested code, if an exit was requested before.
  OutputCommit();
  // Exits with the requested code if one was requested during the commit.
  ~OutputCommit();
  OutputCommit(const OutputCommit&) = delete;
  OutputCommit& operator=(const OutputCommit&) = delete;
};

// For a signal handler (async-signal-safe): exits the process with `code`
// now (std::_Exit) when no commit is in progress, or when the last one ends.
void exit_when_no_commit(int code);

}  // namespace seamesh
