// libFuzzer harness: the dataset list readers. The input is split at 0x01
// bytes into rgb.txt, depth.txt and groundtruth.txt of a TUM folder, which is
// opened (lists, association, ground truth; the images it names do not exist,
// so opening ends with a named error once the lists are read).
#include <filesystem>
#include <string>

#include "fuzz_common.h"
#include "seamesh/core/error.h"
#include "seamesh/io/dataset.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string root = seamesh::fuzz::temp_dir() + "/tum";
  std::filesystem::create_directories(root);
  const char* names[3] = {"tum/rgb.txt", "tum/depth.txt", "tum/groundtruth.txt"};
  size_t begin = 0;
  for (int part = 0; part < 3; ++part) {
    size_t end = begin;
    while (end < size && data[end] != 0x01) ++end;
    seamesh::fuzz::write_input(names[part], data + begin, end - begin);
    begin = end < size ? end + 1 : size;
  }
  try {
    seamesh::DatasetOptions o;
    o.format = "tum";
    (void)seamesh::open_dataset(root, o);
  } catch (const seamesh::Error&) {
  }
  return 0;
}
