#include "seamesh/report/viewer_assets.h"

namespace seamesh {

const EmbeddedFile* find_viewer_asset(const std::string& path) {
  for (const auto& f : viewer_assets())
    if (path == f.path) return &f;
  return nullptr;
}

}  // namespace seamesh
