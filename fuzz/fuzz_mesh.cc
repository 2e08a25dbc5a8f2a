// libFuzzer harness: the PLY (ASCII and binary) and OBJ (+ MTL) readers. The
// first byte picks the reader; for OBJ the rest is split at the first 0x01
// into mesh.obj and mesh.mtl.
#include <string>

#include "fuzz_common.h"
#include "seamesh/core/error.h"
#include "seamesh/mapping/mesh_readers.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  try {
    if (data[0] % 2 == 0) {
      (void)seamesh::read_ply(seamesh::fuzz::write_input("mesh.ply", data + 1, size - 1));
    } else {
      size_t split = 1;
      while (split < size && data[split] != 0x01) ++split;
      const std::string obj = seamesh::fuzz::write_input("mesh.obj", data + 1, split - 1);
      seamesh::fuzz::write_input("mesh.mtl", data + std::min(split + 1, size), size - std::min(split + 1, size));
      (void)seamesh::read_obj(obj);
    }
  } catch (const seamesh::Error&) {
  }
  return 0;
}
