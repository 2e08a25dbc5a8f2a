#include <fmt/format.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/mapping/mesh_writers.h"

namespace seamesh {

namespace fs = std::filesystem;

std::vector<std::string> write_obj(const std::string& obj_path, const TexturedMesh& mesh) {
  const size_t nv = mesh.positions.size();
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k)
      if (f[k] < 0 || static_cast<size_t>(f[k]) >= nv)
        throw Error(fmt::format("write_obj {}: face index {} out of range ({} vertices)", obj_path, f[k], nv));
  const fs::path p(obj_path);
  const std::string stem = p.stem().string();
  const fs::path dir = p.parent_path();
  std::vector<std::string> written;
  const bool textured = mesh.has_texture();
  const bool colors = mesh.colors.size() == nv;

  fmt::memory_buffer out;
  fmt::format_to(std::back_inserter(out), "# seamesh mesh map: {} vertices, {} faces (world frame, metres)\n", nv,
                 mesh.faces.size());
  if (textured) {
    const std::string mtl_name = stem + ".mtl";
    std::string mtl = "# seamesh atlas materials\n";
    for (size_t k = 0; k < mesh.pages.size(); ++k) {
      const std::string image = fmt::format("{}_atlas{}{}", stem, k, mesh.atlas_encoding.extension());
      std::vector<uchar> buf;
      try {
        buf = page_file_bytes(mesh, k);
      } catch (const Error& e) {
        throw IoError(fmt::format("write_obj {}: atlas page {}: {}", obj_path, k, e.what()));
      }
      const std::string image_path = (dir / image).string();
      write_file_atomic(image_path, std::string(buf.begin(), buf.end()));
      written.push_back(image_path);
      mtl += fmt::format("newmtl atlas{}\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nillum 1\nmap_Kd {}\n\n", k, image);
    }
    const std::string mtl_path = (dir / mtl_name).string();
    write_file_atomic(mtl_path, mtl);
    written.push_back(mtl_path);
    fmt::format_to(std::back_inserter(out), "mtllib {}\n", mtl_name);
  }
  for (size_t i = 0; i < nv; ++i) {
    const auto& v = mesh.positions[i];
    if (colors && !textured)
      fmt::format_to(std::back_inserter(out), "v {:.6f} {:.6f} {:.6f} {:.4f} {:.4f} {:.4f}\n", v.x(), v.y(), v.z(),
                     mesh.colors[i][0] / 255.0, mesh.colors[i][1] / 255.0, mesh.colors[i][2] / 255.0);
    else
      fmt::format_to(std::back_inserter(out), "v {:.6f} {:.6f} {:.6f}\n", v.x(), v.y(), v.z());
  }
  if (textured) {
    for (const auto& uv : mesh.face_uvs)
      for (int k = 0; k < 3; ++k) fmt::format_to(std::back_inserter(out), "vt {:.7f} {:.7f}\n", uv[k].x(), 1.0f - uv[k].y());
    // Faces grouped by page, one usemtl per page.
    for (size_t page = 0; page < mesh.pages.size(); ++page) {
      fmt::format_to(std::back_inserter(out), "usemtl atlas{}\n", page);
      for (size_t i = 0; i < mesh.faces.size(); ++i) {
        if (mesh.face_page[i] != static_cast<int>(page)) continue;
        const auto& f = mesh.faces[i];
        const size_t t = 3 * i + 1;
        fmt::format_to(std::back_inserter(out), "f {}/{} {}/{} {}/{}\n", f[0] + 1, t, f[1] + 1, t + 1, f[2] + 1, t + 2);
      }
    }
  } else {
    for (const auto& f : mesh.faces) fmt::format_to(std::back_inserter(out), "f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1);
  }
  write_file_atomic(obj_path, fmt::to_string(out));
  written.push_back(obj_path);
  return written;
}

}  // namespace seamesh
