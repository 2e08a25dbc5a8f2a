#include "seamesh/core/testing.h"

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgproc.hpp>

namespace seamesh::testing {

std::string shared_data_dir() {
  if (const char* e = std::getenv("SEAMESH_DATA_DIR")) return e;
  return SEAMESH_SHARED_DATA_DIR;
}

std::string shared_models_dir() {
  if (const char* e = std::getenv("SEAMESH_MODELS_DIR")) return e;
  return SEAMESH_SHARED_MODELS_DIR;
}

bool exists(const std::string& path) { return std::filesystem::exists(path); }

std::string make_temp_dir(const std::string& tag) {
  static std::atomic<int> counter{0};
  auto p = std::filesystem::temp_directory_path() /
           ("seamesh_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

int count_occurrences(const std::string& s, const std::string& what) {
  int n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

cv::Mat random_texture(int w, int h, uint64_t seed, double blur_sigma) {
  cv::Mat img(h, w, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(img, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(img, img, cv::Size(5, 5), blur_sigma);
  return img;
}

}  // namespace seamesh::testing
