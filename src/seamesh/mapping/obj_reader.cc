#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "seamesh/core/error.h"
#include "seamesh/mapping/mesh_readers.h"

namespace seamesh {

namespace fs = std::filesystem;

namespace {

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  size_t i = 0;
  while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
  return s.substr(i);
}

// Materials of an MTL file: name -> texture map path (relative to the MTL).
std::map<std::string, std::string> read_mtl(const fs::path& mtl_path) {
  std::ifstream in(mtl_path);
  if (!in) throw IoError(fmt::format("{}: cannot open (named by mtllib)", mtl_path.string()));
  std::map<std::string, std::string> maps;
  std::string line, current;
  while (std::getline(in, line)) {
    line = trim(line);
    std::istringstream ls(line);
    std::string kw;
    ls >> kw;
    if (kw == "newmtl") {
      current = trim(line.substr(6));
      maps.emplace(current, "");
    } else if (kw == "map_Kd" && !current.empty()) {
      // The file name is the last token (options such as -s come before it).
      std::string tok, last;
      while (ls >> tok) last = tok;
      maps[current] = last;
    }
  }
  return maps;
}

// One v/vt/vn corner: returns the 0-based vertex and texcoord indices (-1: none).
void parse_corner(const std::string& tok, int nv, int nvt, int* v, int* vt, const std::string& where) {
  int a = 0, b = 0;
  bool has_b = false;
  const size_t s1 = tok.find('/');
  try {
    a = std::stoi(tok.substr(0, s1));
    if (s1 != std::string::npos) {
      const size_t s2 = tok.find('/', s1 + 1);
      const std::string t = tok.substr(s1 + 1, s2 == std::string::npos ? std::string::npos : s2 - s1 - 1);
      if (!t.empty()) {
        b = std::stoi(t);
        has_b = true;
      }
    }
  } catch (const std::exception&) {
    throw IoError(fmt::format("{}: bad face corner '{}'", where, tok));
  }
  *v = a > 0 ? a - 1 : nv + a;  // negative: relative to the end
  *vt = !has_b ? -1 : (b > 0 ? b - 1 : nvt + b);
  if (*v < 0 || *v >= nv) throw IoError(fmt::format("{}: face refers to vertex {} of {}", where, a, nv));
  if (has_b && (*vt < 0 || *vt >= nvt))
    throw IoError(fmt::format("{}: face refers to texture coordinate {} of {}", where, b, nvt));
}

}  // namespace

TexturedMesh read_obj(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(fmt::format("{}: cannot open", path));
  const fs::path dir = fs::path(path).parent_path();
  TexturedMesh m;
  std::vector<Eigen::Vector2f> vts;
  std::vector<std::array<uint8_t, 3>> colours;
  size_t coloured = 0;
  std::map<std::string, std::string> materials;  // name -> map_Kd
  std::map<std::string, int> page_of;            // material -> page index
  int current_page = -1;
  bool any_untextured = false, any_textured = false;
  std::string line;
  int line_no = 0;
  std::vector<int> cv, ct;
  while (std::getline(in, line)) {
    ++line_no;
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    const std::string where = fmt::format("{}:{}", path, line_no);
    std::istringstream ls(line);
    std::string kw;
    ls >> kw;
    if (kw == "v") {
      double x, y, z;
      if (!(ls >> x >> y >> z)) throw IoError(fmt::format("{}: bad vertex line", where));
      m.positions.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
      double r, g, b;
      if (ls >> r >> g >> b) {
        const auto c = [](double u) { return static_cast<uint8_t>(std::clamp(std::lround(u * 255.0), 0L, 255L)); };
        colours.push_back({c(r), c(g), c(b)});
        ++coloured;
      } else {
        colours.push_back({200, 200, 200});
      }
    } else if (kw == "vt") {
      double u, v;
      if (!(ls >> u >> v)) throw IoError(fmt::format("{}: bad texture coordinate line", where));
      vts.emplace_back(static_cast<float>(u), static_cast<float>(1.0 - v));  // OBJ v is up
    } else if (kw == "mtllib") {
      const std::string name = trim(line.substr(6));
      for (const auto& [k, v] : read_mtl(dir / name)) materials[k] = v;
    } else if (kw == "usemtl") {
      const std::string name = trim(line.substr(6));
      const auto it = materials.find(name);
      if (it == materials.end()) throw IoError(fmt::format("{}: material '{}' is not in any mtllib", where, name));
      if (it->second.empty()) throw IoError(fmt::format("{}: material '{}' has no map_Kd texture", where, name));
      auto pit = page_of.find(name);
      if (pit == page_of.end()) {
        const fs::path png = dir / it->second;
        cv::Mat page = cv::imread(png.string(), cv::IMREAD_COLOR);
        if (page.empty()) throw IoError(fmt::format("{}: cannot read texture '{}' of material '{}'", path, png.string(), name));
        pit = page_of.emplace(name, static_cast<int>(m.pages.size())).first;
        m.pages.push_back(page);
      }
      current_page = pit->second;
    } else if (kw == "f") {
      cv.clear();
      ct.clear();
      std::string tok;
      while (ls >> tok) {
        int v, t;
        parse_corner(tok, static_cast<int>(m.positions.size()), static_cast<int>(vts.size()), &v, &t, where);
        cv.push_back(v);
        ct.push_back(t);
      }
      if (cv.size() < 3) throw IoError(fmt::format("{}: face with {} vertices", where, cv.size()));
      const bool textured = current_page >= 0 && std::all_of(ct.begin(), ct.end(), [](int t) { return t >= 0; });
      (textured ? any_textured : any_untextured) = true;
      for (size_t j = 1; j + 1 < cv.size(); ++j) {
        m.faces.emplace_back(cv[0], cv[j], cv[j + 1]);
        if (textured) {
          m.face_uvs.push_back({vts[ct[0]], vts[ct[j]], vts[ct[j + 1]]});
          m.face_page.push_back(current_page);
        }
      }
    }
    // Other statements (vn, o, g, s, l, ...) carry nothing the mesh holds.
  }
  if (any_textured && any_untextured)
    throw IoError(fmt::format("{}: some faces have a texture and some do not", path));
  if (!any_textured) {
    m.face_uvs.clear();
    m.face_page.clear();
  }
  if (coloured == m.positions.size() && coloured > 0) m.colors = std::move(colours);
  return m;
}

TexturedMesh read_mesh(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".ply") return read_ply(path);
  if (ext == ".obj") return read_obj(path);
  throw IoError(fmt::format("{}: unknown mesh format '{}' (read: .ply, .obj)", path, ext));
}

}  // namespace seamesh
