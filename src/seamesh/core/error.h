#pragma once
// Typed failure at the boundary. Everything a user can get wrong (a file, a
// setting, a frame) is reported with one of these, and the message names the
// file, key or frame. The CLI catches them and exits non-zero.
#include <stdexcept>
#include <string>

namespace seamesh {

// Base class of every error seamesh reports to a user.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

// A file that is missing, unreadable or malformed. The message names the file
// (and the line, where there is one).
class IoError : public Error {
 public:
  using Error::Error;
};

// A settings key that is missing, of the wrong type or out of range. The
// message names the key and the settings file.
class SettingsError : public Error {
 public:
  using Error::Error;
};

// The user asked the command to stop (SIGINT, SIGTERM) before it finished.
// Not an Error: no handler of bad input takes it for one. The CLI exits
// with 130, after the command removed what it had not finished.
class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(const std::string& what) : std::runtime_error(what) {}
};

// An internal invariant violated: a bug in seamesh, not a user mistake. Not
// an Error, so no handler of bad input (a skipped frame, a refused file)
// takes it for one; the CLI exits with kExitInternalError and asks for a
// bug report.
class InternalError : public std::logic_error {
 public:
  explicit InternalError(const std::string& what) : std::logic_error(what) {}
};

#define SEAMESH_CHECK(cond, msg)                                                      \
  do {                                                                                \
    if (!(cond))                                                                      \
      throw ::seamesh::InternalError(std::string("internal check failed: ") + #cond + \
                                     " (" + std::string(msg) + ") at " + __FILE__ +   \
                                     ":" + std::to_string(__LINE__));                 \
  } while (0)

}  // namespace seamesh
