#include "seamesh/report/viewer_site.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/report/base64.h"
#include "seamesh/report/viewer_assets.h"

namespace fs = std::filesystem;

namespace seamesh {
namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw IoError("cannot read " + p.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The files the page loads itself; everything else (report, previews, CSVs)
// is only linked, so data.js stays as small as the map allows.
bool loaded_by_page(const std::string& rel) {
  return rel == "scene.glb" || rel == "scene_raw.glb" || rel == "summary.json" || rel == "trajectory.tum" ||
         rel == "keyframes.tum" || rel == "groundtruth_aligned.tum" || rel == "trajectory_online.tum";
}

}  // namespace

std::string mime_type_for(const std::string& path) {
  const std::string ext = lower(fs::path(path).extension().string());
  static const std::pair<const char*, const char*> kTypes[] = {
      {".html", "text/html; charset=utf-8"},   {".htm", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"}, {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},     {".json", "application/json"},
      {".glb", "model/gltf-binary"},           {".gltf", "model/gltf+json"},
      {".png", "image/png"},                   {".jpg", "image/jpeg"},
      {".jpeg", "image/jpeg"},                 {".svg", "image/svg+xml"},
      {".csv", "text/csv; charset=utf-8"},     {".tum", "text/plain; charset=utf-8"},
      {".txt", "text/plain; charset=utf-8"},   {".yaml", "text/plain; charset=utf-8"},
      {".ply", "application/octet-stream"},    {".obj", "text/plain; charset=utf-8"},
      {".mtl", "text/plain; charset=utf-8"},   {".wasm", "application/wasm"},
  };
  for (const auto& [e, type] : kTypes)
    if (ext == e) return type;
  return "application/octet-stream";
}

std::optional<std::string> sanitize_request_path(const std::string& target) {
  std::string path = target.substr(0, target.find_first_of("?#"));
  if (path.empty() || path[0] != '/') return std::nullopt;
  std::string decoded;
  for (size_t i = 0; i < path.size(); ++i) {
    char c = path[i];
    if (c == '%') {
      if (i + 2 >= path.size()) return std::nullopt;
      const int hi = hex_value(path[i + 1]), lo = hex_value(path[i + 2]);
      if (hi < 0 || lo < 0) return std::nullopt;
      c = static_cast<char>(hi * 16 + lo);
      i += 2;
    }
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f || c == '\\') return std::nullopt;
    decoded += c;
  }
  // Split on '/', dropping empty components ("//"), rejecting "." and "..".
  std::string out;
  size_t start = 1;
  while (start <= decoded.size()) {
    size_t end = decoded.find('/', start);
    if (end == std::string::npos) end = decoded.size();
    const std::string part = decoded.substr(start, end - start);
    if (part == "." || part == "..") return std::nullopt;
    if (!part.empty()) {
      if (!out.empty()) out += '/';
      out += part;
    }
    start = end + 1;
  }
  return out;
}

std::vector<std::string> list_output_files(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw IoError("not a folder: " + dir);
  const fs::path root = fs::canonical(dir, ec);
  if (ec) throw IoError("cannot open folder " + dir + ": " + ec.message());
  std::vector<std::string> files;
  auto scan = [&](const fs::path& sub, const std::string& prefix) {
    std::error_code e;
    for (fs::directory_iterator it(sub, e), end; !e && it != end; it.increment(e)) {
      const std::string name = it->path().filename().string();
      if (name.empty() || name[0] == '.') continue;
      std::error_code fe;
      if (!fs::is_regular_file(it->path(), fe)) continue;
      // A symlink may point anywhere; only serve what really lies inside the folder.
      const fs::path real = fs::canonical(it->path(), fe);
      if (fe) continue;
      const std::string r = real.string(), base = root.string() + "/";
      if (r.compare(0, base.size(), base) != 0) continue;
      files.push_back(prefix + name);
    }
  };
  scan(root, "");
  if (fs::is_directory(root / "previews", ec)) scan(root / "previews", "previews/");
  std::sort(files.begin(), files.end());
  return files;
}

std::string manifest_json(const std::vector<std::string>& files) {
  return nlohmann::json{{"files", files}}.dump(1) + "\n";
}

std::string static_data_js(const std::string& dir, const std::vector<std::string>& files) {
  nlohmann::json embedded = nlohmann::json::object();
  std::string out = "// Generated by `seamesh view --static`: the map, embedded for file:// use.\n";
  out += "window.SEAMESH_DATA = {\"manifest\": " + nlohmann::json(files).dump() + ", \"files\": {";
  bool first = true;
  for (const auto& rel : files) {
    if (!loaded_by_page(rel)) continue;
    out += first ? "\n" : ",\n";
    first = false;
    out += nlohmann::json(rel).dump() + ": \"" + base64_encode(read_file(fs::path(dir) / rel)) + "\"";
  }
  out += "\n}};\n";
  return out;
}

void write_static_viewer(const std::string& data_dir, const std::string& out_dir) {
  const auto files = list_output_files(data_dir);
  ensure_directory(out_dir);
  std::error_code ec;
  if (fs::equivalent(data_dir, out_dir, ec))
    throw IoError("--static folder " + out_dir + " is the output folder itself; choose another folder");
  ensure_directory((fs::path(out_dir) / "data" / "previews").string());
  for (const auto& a : viewer_assets())
    write_file_atomic((fs::path(out_dir) / a.path).string(),
                      std::string(reinterpret_cast<const char*>(a.data), a.size));
  for (const auto& rel : files) {
    const fs::path dst = fs::path(out_dir) / "data" / rel;
    fs::copy_file(fs::path(data_dir) / rel, dst, fs::copy_options::overwrite_existing, ec);
    if (ec) throw IoError("cannot copy " + (fs::path(data_dir) / rel).string() + " to " + dst.string() + ": " + ec.message());
  }
  write_file_atomic((fs::path(out_dir) / "data" / "manifest.json").string(), manifest_json(files));
  write_file_atomic((fs::path(out_dir) / "data.js").string(), static_data_js(data_dir, files));
}

}  // namespace seamesh
