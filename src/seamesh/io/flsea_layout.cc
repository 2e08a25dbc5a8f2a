// FLSea-VI dive folders and plain image folders.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <map>

#include "seamesh/core/error.h"
#include "seamesh/io/dataset_layouts.h"

namespace fs = std::filesystem;

namespace seamesh::internal {
namespace {

std::string lower(std::string s) {
  for (auto& c : s) c = (char)std::tolower((unsigned char)c);
  return s;
}

bool is_image_file(const fs::path& p) {
  static const char* exts[] = {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".exr", ".bmp", ".pgm", ".ppm"};
  const std::string e = lower(p.extension().string());
  for (const char* x : exts)
    if (e == x) return true;
  return false;
}

std::vector<fs::path> sorted_images(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && is_image_file(e.path())) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// FLSea archives sometimes nest the dive folder twice (dive/dive/imgs).
std::optional<fs::path> find_flsea_dive(const fs::path& root) {
  fs::path cur = root;
  for (int depth = 0; depth < 3; ++depth) {
    if (fs::is_directory(cur / "imgs") && fs::is_directory(cur / "depth")) return cur;
    std::vector<fs::path> subdirs;
    for (const auto& e : fs::directory_iterator(cur))
      if (e.is_directory()) subdirs.push_back(e.path());
    if (subdirs.size() != 1) return std::nullopt;
    cur = subdirs[0];
  }
  return std::nullopt;
}

}  // namespace

std::optional<DatasetLayout> try_flsea_layout(const std::string& root_in, const DatasetOptions& o) {
  const auto dive = find_flsea_dive(root_in);
  if (!dive) return std::nullopt;
  DatasetLayout L;
  L.format = "flsea";
  L.root = dive->string();
  // Depth files: <ts>_SeaErra_abs_depth.tif, float32 metres.
  std::map<std::string, std::string> depth_by_ts;
  for (const auto& p : sorted_images(*dive / "depth")) {
    const std::string name = p.filename().string();
    const auto pos = name.find('_');
    depth_by_ts[name.substr(0, pos)] = "depth/" + name;
  }
  const bool seaerra = o.flsea_use_seaerra && fs::is_directory(*dive / "seaErra");
  size_t skipped = 0;
  for (const auto& p : sorted_images(*dive / "imgs")) {
    const std::string ts = p.stem().string();
    auto it = depth_by_ts.find(ts);
    if (it == depth_by_ts.end()) {
      ++skipped;
      continue;
    }
    FrameEntry e;
    try {
      e.stamp_s = std::stod(ts) * 1e-7;  // <ts> is unix seconds x 1e7
    } catch (const std::exception&) {
      throw IoError(fmt::format("FLSea image '{}': file name is not a timestamp (unix seconds x 1e7)", p.string()));
    }
    e.depth_stamp_s = e.stamp_s;  // one stamp names both files
    e.color_rel = seaerra ? "seaErra/" + ts + "_SeaErra.tiff" : "imgs/" + p.filename().string();
    e.depth_rel = it->second;
    L.frames.push_back(e);
  }
  if (L.frames.empty())
    throw IoError(fmt::format("FLSea folder '{}': no image in imgs/ has a matching depth/<ts>_SeaErra_abs_depth.tif",
                              L.root));
  if (skipped) spdlog::warn("FLSea folder '{}': {} images without depth skipped", L.root, skipped);
  std::sort(L.frames.begin(), L.frames.end(), [](auto& a, auto& b) { return a.stamp_s < b.stamp_s; });
  return L;
}

std::optional<DatasetLayout> try_folder_layout(const std::string& root, const DatasetOptions& o) {
  const fs::path r(root);
  fs::path color_dir;
  for (const char* name : {"rgb", "color", "colour", "image", "images"})
    if (fs::is_directory(r / name)) {
      color_dir = r / name;
      break;
    }
  if (color_dir.empty() || !fs::is_directory(r / "depth")) return std::nullopt;
  const auto colors = sorted_images(color_dir);
  const auto depths = sorted_images(r / "depth");
  if (colors.empty()) throw IoError(fmt::format("folder '{}' holds no images", color_dir.string()));
  if (colors.size() != depths.size())
    throw IoError(fmt::format("folder dataset '{}': {} colour images but {} depth images; they are paired in sorted "
                              "order and must match",
                              root, colors.size(), depths.size()));
  DatasetLayout L;
  L.format = "folder";
  L.root = root;
  L.depth_factor = o.depth_factor > 0 ? o.depth_factor : 1000.0;
  for (size_t i = 0; i < colors.size(); ++i)
    L.frames.push_back({(double)i / o.fps, (double)i / o.fps, fs::relative(colors[i], r).string(),
                        fs::relative(depths[i], r).string()});
  return L;
}

}  // namespace seamesh::internal
