// bag_read_bench: frames per second of reading a sequence (load(i) for every
// frame: decode colour and depth) from the TUM folder and from the same
// frames written as a bag (raw Image messages, as TUM publishes them, and
// png CompressedImage). Prints the median over repeats.
//   bag_read_bench [--dataset DIR] [--settings FILE] [--repeats N]
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <unistd.h>

#include "seamesh/core/heap_tuning.h"
#include "seamesh/core/camera_settings.h"
#include "seamesh/core/stats.h"
#include "seamesh/core/timer.h"
#include "seamesh/rosbag/bag_dataset.h"
#include "seamesh/rosbag/test_bag.h"

namespace fs = std::filesystem;
using namespace seamesh;

namespace {

double read_all_fps(const Dataset& ds) {
  Stopwatch sw;
  for (size_t i = 0; i < ds.size(); ++i) (void)ds.load(i);
  return ds.size() / (sw.elapsed_ms() / 1000.0);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("Read speed of a bag against the TUM folder");
  std::string dataset = std::string(SEAMESH_BENCH_DATA_DIR) + "/tum_fr1_rpy_150";
  std::string settings_path = std::string(SEAMESH_SETTINGS_DIR) + "/tum_fr1.yaml";
  int repeats = 5;
  app.add_option("--dataset", dataset, "TUM folder");
  app.add_option("--settings", settings_path, "Its settings (camera, DepthMapFactor)");
  app.add_option("--repeats", repeats, "Reads of the whole sequence per input");
  CLI11_PARSE(app, argc, argv);
  seamesh::keep_frame_buffers_in_heap();
  spdlog::set_level(spdlog::level::warn);
  register_bag_reader();
  const Settings s = Settings::load(settings_path);
  const DatasetOptions o = read_dataset_options(s);
  const auto folder = open_dataset(dataset, o);
  const std::string dir = (fs::temp_directory_path() / fmt::format("bag_read_bench_{}", ::getpid())).string();
  fs::create_directories(dir);
  TestBagOptions raw, png;
  png.rgb_encoding = "png";
  png.depth_encoding = "compressedDepth";
  write_test_bag(*folder, read_camera(s), dir + "/raw.bag", raw);
  write_test_bag(*folder, read_camera(s), dir + "/png.bag", png);
  const auto bag_raw = open_dataset(dir + "/raw.bag", o);
  const auto bag_png = open_dataset(dir + "/png.bag", o);
  fmt::print("{} frames of {}, {} repeats, median frames/s of load(i) over the sequence\n", folder->size(), dataset,
             repeats);
  fmt::print("{:<44} {:>10}\n", "input", "frames/s");
  // Interleaved, so that the load of a shared machine falls on every input alike.
  const std::vector<std::pair<std::string, const Dataset*>> inputs{
      {"TUM folder (png files)", folder.get()},
      {"bag, sensor_msgs/Image rgb8 + 32FC1", bag_raw.get()},
      {"bag, CompressedImage png + compressedDepth", bag_png.get()}};
  std::vector<std::vector<double>> fps(inputs.size());
  for (int r = 0; r < repeats; ++r)
    for (size_t k = 0; k < inputs.size(); ++k) fps[k].push_back(read_all_fps(*inputs[k].second));
  for (size_t k = 0; k < inputs.size(); ++k) fmt::print("{:<44} {:>10.1f}\n", inputs[k].first, median(fps[k]));
  std::error_code ec;
  fs::remove_all(dir, ec);
  return 0;
}
