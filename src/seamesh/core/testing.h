#pragma once
// Helpers for tests: where the real data lives, and temporary folders.
#include <cstdint>
#include <opencv2/core.hpp>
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
// A w x h BGR image of uniform noise (cv::RNG(seed)) blurred with a 5x5
// Gaussian of blur_sigma px: texture with corners at every scale, the same
// for the same seed.
cv::Mat random_texture(int w, int h, uint64_t seed, double blur_sigma);
// How many times `what` occurs in `s` (overlapping occurrences count).
int count_occurrences(const std::string& s, const std::string& what);

}  // namespace seamesh::testing

// Skips the current GoogleTest test with a message naming the missing path.
#define SEAMESH_REQUIRE_DATA(path)                                                 \
  do {                                                                             \
    if (!::seamesh::testing::exists(path)) GTEST_SKIP() << "test data missing: " << (path); \
  } while (0)
