#pragma once
// Writes the mapping outputs into a folder: mesh.ply, mesh.obj (+ mesh.mtl,
// mesh_atlas<k>.jpg or .png, Mapping.atlas_format), scene.glb, scene_raw.glb (when the raw texture is kept
// as well: the viewer toggles them) and mapping.csv. Every file is atomic,
// so this is also what a periodic checkpoint calls.
#include <string>
#include <vector>

#include "seamesh/core/pose.h"
#include "seamesh/mapping/mesh_mapper.h"

namespace seamesh {

struct MapOutputPaths {
  std::string ply, obj, glb, glb_raw, csv;  // glb_raw empty when not written
  std::vector<std::string> obj_files;        // the OBJ's material and atlas pages, then the OBJ
  size_t vertices = 0, triangles = 0, pages = 0;
};

// `trajectory` (camera poses, world frame) becomes the GLB's line strip.
// `mesh` (optional) receives the main mesh as written, pages encoded, so
// that the caller's previews need not build it again.
// Throws IoError naming the file that could not be written.
MapOutputPaths write_map_outputs(const std::string& out_dir, const MeshMapper& mapper, const Trajectory& trajectory,
                                 const std::vector<MappingFrameStats>& stats, TexturedMesh* mesh = nullptr);

// mapping.csv alone (header + one row per frame).
void write_mapping_csv(const std::string& path, const std::vector<MappingFrameStats>& stats);

}  // namespace seamesh
