// Stereo folder layouts: EuRoC MAV (cam0/ + cam1/) and plain left/ + right/,
// and the right/ images beside an RGB-D layout's colour images.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>

#include "seamesh/core/error.h"
#include "seamesh/io/dataset_layouts.h"
#include "seamesh/io/text_table.h"
#include "seamesh/io/trajectory_io.h"

namespace fs = std::filesystem;

namespace seamesh::internal {
namespace {

bool is_image_name(const fs::path& p) {
  std::string e = p.extension().string();
  for (auto& c : e) c = (char)std::tolower((unsigned char)c);
  for (const char* x : {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".pgm", ".ppm", ".exr"})
    if (e == x) return true;
  return false;
}

std::vector<fs::path> images_in(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && is_image_name(e.path())) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// EuRoC's camN/data.csv: `#timestamp [ns],filename`, images in camN/data/.
std::map<long long, std::string> read_euroc_camera(const fs::path& cam) {
  const std::string csv = (cam / "data.csv").string();
  std::map<long long, std::string> out;
  std::ifstream in(csv);
  if (!in) throw IoError(fmt::format("EuRoC camera list '{}' cannot be read", csv));
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const size_t comma = line.find(',');
    if (comma == std::string::npos) throw IoError(fmt::format("{}:{}: expected 'timestamp_ns,filename'", csv, n));
    long long t = 0;
    try {
      size_t pos = 0;
      t = std::stoll(line.substr(0, comma), &pos);
      if (pos != comma) throw std::invalid_argument("trailing");
    } catch (const std::exception&) {
      throw IoError(fmt::format("{}:{}: '{}' is not a timestamp in nanoseconds", csv, n, line.substr(0, comma)));
    }
    std::string file = line.substr(comma + 1);
    file.erase(0, file.find_first_not_of(' '));
    out[t] = (cam.filename() / "data" / file).string();
  }
  if (out.empty()) throw IoError(fmt::format("EuRoC camera list '{}' lists no images", csv));
  return out;
}

}  // namespace

std::optional<DatasetLayout> try_euroc_layout(const std::string& root_in, const DatasetOptions&) {
  fs::path root(root_in);
  if (fs::is_directory(root / "mav0")) root /= "mav0";
  if (!fs::exists(root / "cam0" / "data.csv") || !fs::exists(root / "cam1" / "data.csv")) return std::nullopt;
  const auto left = read_euroc_camera(root / "cam0");
  const auto right = read_euroc_camera(root / "cam1");
  DatasetLayout L;
  L.format = "euroc";
  L.root = root.string();
  size_t unpaired = 0;
  for (const auto& [t, file] : left) {
    auto it = right.find(t);
    if (it == right.end()) {
      ++unpaired;
      continue;
    }
    FrameEntry e;
    e.stamp_s = e.depth_stamp_s = (double)t * 1e-9;
    e.color_rel = file;
    e.right_rel = it->second;
    L.frames.push_back(e);
  }
  if (L.frames.empty())
    throw IoError(fmt::format("EuRoC folder '{}': no cam0 image has a cam1 image of the same stamp", L.root));
  if (unpaired) spdlog::warn("EuRoC folder '{}': {} cam0 images without a cam1 image of the same stamp skipped", L.root, unpaired);
  return L;
}

std::optional<DatasetLayout> try_stereo_folder_layout(const std::string& root, const DatasetOptions& o) {
  const fs::path r(root);
  if (!fs::is_directory(r / "left") || !fs::is_directory(r / "right")) return std::nullopt;
  const auto lefts = images_in(r / "left"), rights = images_in(r / "right");
  if (lefts.empty()) throw IoError(fmt::format("stereo folder '{}': left/ holds no images", root));
  if (lefts.size() != rights.size())
    throw IoError(fmt::format("stereo folder '{}': {} left images but {} right images; they are paired in sorted "
                              "order and must match",
                              root, lefts.size(), rights.size()));
  std::vector<fs::path> depths;
  if (fs::is_directory(r / "depth")) {
    depths = images_in(r / "depth");
    if (depths.size() != lefts.size())
      throw IoError(fmt::format("stereo folder '{}': {} left images but {} depth images", root, lefts.size(),
                                depths.size()));
  }
  std::vector<double> stamps;
  const fs::path times = r / "times.txt";
  if (fs::exists(times)) {
    for (const auto& row : read_text_rows(times.string()))
      stamps.push_back(parse_double_field(row.fields[0], times.string(), row.line_number));
    if (stamps.size() != lefts.size())
      throw IoError(fmt::format("'{}' lists {} stamps for {} image pairs", times.string(), stamps.size(), lefts.size()));
  }
  DatasetLayout L;
  L.format = "stereo";
  L.root = root;
  L.depth_factor = o.depth_factor > 0 ? o.depth_factor : 1000.0;
  for (size_t i = 0; i < lefts.size(); ++i) {
    FrameEntry e;
    e.stamp_s = e.depth_stamp_s = stamps.empty() ? (double)i / o.fps : stamps[i];
    e.color_rel = fs::relative(lefts[i], r).string();
    e.right_rel = fs::relative(rights[i], r).string();
    if (!depths.empty()) e.depth_rel = fs::relative(depths[i], r).string();
    L.frames.push_back(e);
  }
  if (fs::exists(r / "groundtruth.txt")) L.ground_truth = read_tum((r / "groundtruth.txt").string());
  return L;
}

void attach_right_images(DatasetLayout* L) {
  const fs::path root(L->root);
  if (!fs::is_directory(root / "right") || L->frames.empty()) return;
  size_t found = 0;
  std::string missing;
  for (auto& f : L->frames) {
    const fs::path right = fs::path("right") / fs::path(f.color_rel).filename();
    if (fs::exists(root / right)) {
      f.right_rel = right.string();
      ++found;
    } else if (missing.empty()) {
      missing = f.color_rel;
    }
  }
  if (found == 0) return;
  if (found != L->frames.size())
    throw IoError(fmt::format("dataset '{}': right/ holds images for {} of {} frames; '{}' has no right/{}", L->root,
                              found, L->frames.size(), missing, fs::path(missing).filename().string()));
}

}  // namespace seamesh::internal
