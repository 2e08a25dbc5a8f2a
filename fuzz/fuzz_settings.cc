// libFuzzer harness: the settings reader (ORB-SLAM2-style YAML subset) and
// the typed getters every stage uses on what it read.
#include <string>

#include "fuzz_common.h"
#include "seamesh/core/error.h"
#include "seamesh/core/settings.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const seamesh::Settings s = seamesh::Settings::from_string(std::string(reinterpret_cast<const char*>(data), size), "fuzz.yaml");
    for (const auto& k : s.unused_keys()) {
      try {
        (void)s.get_double_or(k, 0.0);
      } catch (const seamesh::Error&) {
      }
      try {
        (void)s.get_int_or(k, 0);
      } catch (const seamesh::Error&) {
      }
      try {
        (void)s.get_bool_or(k, false);
      } catch (const seamesh::Error&) {
      }
    }
    (void)s.effective_yaml();
  } catch (const seamesh::Error&) {
  }
  return 0;
}
