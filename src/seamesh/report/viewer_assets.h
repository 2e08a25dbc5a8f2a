#pragma once
// The browser viewer (web/dist), embedded into the binary at build time, so
// `seamesh view` works without the source tree and without Node.js.
#include <cstddef>
#include <string>
#include <vector>

namespace seamesh {

struct EmbeddedFile {
  const char* path;            // relative to web/dist, '/'-separated, e.g. "viewer.js"
  const unsigned char* data;   // `size` bytes (followed by one NUL not counted)
  size_t size;
};

// Every file of web/dist, as it was when the binary was built.
const std::vector<EmbeddedFile>& viewer_assets();

// The asset at `path` ("index.html"), or nullptr.
const EmbeddedFile* find_viewer_asset(const std::string& path);

}  // namespace seamesh
