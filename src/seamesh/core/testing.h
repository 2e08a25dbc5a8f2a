#pragma once
// Helpers for tests: where the real data lives, and temporary folders.
#include <string>

namespace seamesh::testing {

// ../shared/data relative to the project root, or $SEAMESH_DATA_DIR.
std::string shared_data_dir();
// ../shared/models, or $SEAMESH_MODELS_DIR.
std::string shared_models_dir();
// True when `path` exists.
bool exists(const std::string& path);
// A fresh, empty temporary directory, unique per call.
std::string make_temp_dir(const std::string& tag);

}  // namespace seamesh::testing

// Skips the current GoogleTest test with a message naming the missing path.
#define SEAMESH_REQUIRE_DATA(path)                                                 \
  do {                                                                             \
    if (!::seamesh::testing::exists(path)) GTEST_SKIP() << "test data missing: " << (path); \
  } while (0)
