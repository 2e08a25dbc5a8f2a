#pragma once
// Mesh files that standard tools open (MeshLab, Blender, glTF viewers).
// Every file is written atomically (temporary file, then rename), so an
// interrupted run leaves either the previous file or the new one.
// All throw IoError naming the path on failure, and Error on a mesh whose
// indices are out of range.
#include <array>
#include <string>
#include <vector>

#include "seamesh/core/mesh.h"
#include "seamesh/core/pose.h"

namespace seamesh {

// Binary little-endian PLY: vertex x y z (float, world metres) with red green
// blue (uchar), face vertex_indices (uchar count, int indices).
void write_ply(const std::string& path, const TexturedMesh& mesh);

// Wavefront OBJ + MTL + one PNG per atlas page, beside `obj_path`
// (mesh.obj -> mesh.mtl, mesh_atlas0.png, ...). OBJ texture coordinates have
// v up, so v is flipped from TexturedMesh's convention. A mesh without
// texture is written with per-vertex colours (`v x y z r g b`, as MeshLab
// reads them) and no MTL. Returns the paths written.
std::vector<std::string> write_obj(const std::string& obj_path, const TexturedMesh& mesh);

struct GlbOptions {
  // The camera trajectory as a line strip (camera centres, world frame).
  // Empty: no trajectory.
  std::vector<Eigen::Vector3d> trajectory_world;
  // Colour of the trajectory line, linear RGB in [0, 1].
  std::array<double, 3> trajectory_rgb{1.0, 0.35, 0.1};
};

// Binary glTF 2.0 with the textured mesh (one primitive per atlas page, PNG
// textures embedded, unlit materials so the texture's photometry is shown;
// vertex colours without a texture) and the trajectory. The root node has
// the transform diag(1, -1, -1): our world (the first camera: x right, y
// down, z forward) to glTF's y up, so the model stands upright.
void write_glb(const std::string& path, const TexturedMesh& mesh, const GlbOptions& options = {});

// What a GLB holds, read back with tinygltf (for tests and checks).
struct GlbInfo {
  int meshes = 0, primitives = 0, images = 0, textures = 0, materials = 0;
  size_t triangles = 0;        // over triangle primitives
  size_t line_strip_points = 0;
  std::array<double, 16> root_matrix{};  // column-major, as glTF
  std::vector<std::array<int, 2>> image_sizes;  // decoded width, height
};
// Throws IoError naming the path when tinygltf cannot load the file.
GlbInfo read_glb_info(const std::string& path);

}  // namespace seamesh
