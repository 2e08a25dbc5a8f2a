#pragma once
// Shared by the libFuzzer harnesses (fuzz/README.md): the readers take paths,
// so each input is written to a file in a per-process temporary folder first.
// A reader may refuse an input only with seamesh::Error (bad input, named);
// anything else escaping it (InternalError, std::bad_alloc, out_of_range, a
// crash, a sanitizer report) is a finding.
#include <stdlib.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

#include <spdlog/spdlog.h>

// Warnings about bad lines are the readers' job, but printing one per input
// slows the fuzzer tenfold: off.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);
  return 0;
}

namespace seamesh::fuzz {

inline const std::string& temp_dir() {
  static const std::string dir = [] {
    std::string t = "/tmp/seamesh_fuzz_XXXXXX";
    if (!mkdtemp(t.data())) abort();
    return t;
  }();
  return dir;
}

// Writes bytes to DIR/name and returns the path.
inline std::string write_input(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = temp_dir() + "/" + name;
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

}  // namespace seamesh::fuzz
