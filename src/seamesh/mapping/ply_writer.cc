#include <fmt/format.h>

#include <cstring>
#include <fstream>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/mapping/mesh_writers.h"

namespace seamesh {

namespace {
template <class T>
void put(std::string& s, const T& v) {
  // PLY binary_little_endian; every platform we build on is little-endian.
  const char* p = reinterpret_cast<const char*>(&v);
  s.append(p, sizeof(T));
}
}  // namespace

void write_ply(const std::string& path, const TexturedMesh& mesh) {
  const size_t nv = mesh.positions.size();
  const bool colors = mesh.colors.size() == nv;
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k)
      if (f[k] < 0 || static_cast<size_t>(f[k]) >= nv)
        throw Error(fmt::format("write_ply {}: face index {} out of range ({} vertices)", path, f[k], nv));
  std::string s = fmt::format(
      "ply\nformat binary_little_endian 1.0\ncomment seamesh textured mesh map (world frame, metres)\n"
      "element vertex {}\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "element face {}\nproperty list uchar int vertex_indices\nend_header\n",
      nv, mesh.faces.size());
  s.reserve(s.size() + nv * 15 + mesh.faces.size() * 13);
  for (size_t i = 0; i < nv; ++i) {
    for (int k = 0; k < 3; ++k) put<float>(s, mesh.positions[i][k]);
    const std::array<uint8_t, 3> c = colors ? mesh.colors[i] : std::array<uint8_t, 3>{200, 200, 200};
    s.append(reinterpret_cast<const char*>(c.data()), 3);
  }
  for (const auto& f : mesh.faces) {
    put<uint8_t>(s, 3);
    for (int k = 0; k < 3; ++k) put<int32_t>(s, f[k]);
  }
  write_file_atomic(path, s);
}

}  // namespace seamesh
