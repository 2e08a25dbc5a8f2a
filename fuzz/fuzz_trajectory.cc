// libFuzzer harness: the TUM, KITTI and EuRoC trajectory readers and the
// format detection. The first byte picks the reader.
#include "fuzz_common.h"
#include "seamesh/core/error.h"
#include "seamesh/io/trajectory_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string path = seamesh::fuzz::write_input("trajectory.txt", data + 1, size - 1);
  try {
    switch (data[0] % 4) {
      case 0: (void)seamesh::read_tum(path); break;
      case 1: (void)seamesh::read_kitti(path); break;
      case 2: (void)seamesh::read_euroc(path); break;
      default: (void)seamesh::read_trajectory(path, seamesh::TrajectoryFormat::kAuto); break;
    }
  } catch (const seamesh::Error&) {
  }
  return 0;
}
