// seamesh_test_bag: writes a TUM folder as a bag in TUM's bag topic layout
// (tests/e2e/bag_run.sh, the node's test, bench/bag_read_bench.sh).
//   seamesh_test_bag TUM_DIR CAMERA_SETTINGS OUT.bag [FRAMES] [RGB_ENCODING] [DEPTH_ENCODING]
#include <spdlog/spdlog.h>

#include <iostream>

#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/core/settings.h"
#include "seamesh/rosbag/test_bag.h"

int main(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: seamesh_test_bag TUM_DIR CAMERA_SETTINGS OUT.bag [FRAMES] [RGB_ENCODING] [DEPTH_ENCODING]\n";
    return 1;
  }
  try {
    spdlog::set_level(spdlog::level::warn);
    seamesh::TestBagOptions o;
    if (argc > 4) o.frames = std::stoul(argv[4]);
    if (argc > 5) o.rgb_encoding = argv[5];
    if (argc > 6) o.depth_encoding = argv[6];
    const seamesh::Settings s = seamesh::Settings::load(argv[2]);
    const auto ds = seamesh::open_dataset(argv[1], seamesh::read_dataset_options(s));
    seamesh::write_test_bag(*ds, seamesh::read_camera(s), argv[3], o);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "seamesh_test_bag: " << e.what() << "\n";
    return 1;
  }
}
