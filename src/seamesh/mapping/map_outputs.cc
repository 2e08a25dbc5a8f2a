#include "seamesh/mapping/map_outputs.h"

#include <filesystem>

#include "seamesh/core/atomic_file.h"
#include "seamesh/mapping/mesh_writers.h"

namespace seamesh {

void write_mapping_csv(const std::string& path, const std::vector<MappingFrameStats>& stats) {
  std::string s = mapping_csv_header() + "\n";
  for (const auto& r : stats) s += mapping_csv_row(r) + "\n";
  write_file_atomic(path, s);
}

MapOutputPaths write_map_outputs(const std::string& out_dir, const MeshMapper& mapper, const Trajectory& trajectory,
                                 const std::vector<MappingFrameStats>& stats, TexturedMesh* mesh_out) {
  namespace fs = std::filesystem;
  ensure_directory(out_dir);
  const fs::path dir(out_dir);
  MapOutputPaths out;
  const TextureSource main_source =
      mapper.has_texture(TextureSource::kEnhanced) ? TextureSource::kEnhanced : TextureSource::kRaw;
  TexturedMesh mesh = mapper.build_mesh(main_source);
  encode_pages(&mesh);  // once, for the OBJ's atlas and the GLB
  out.vertices = mesh.num_vertices();
  out.triangles = mesh.num_faces();
  out.pages = mesh.pages.size();
  out.ply = (dir / "mesh.ply").string();
  write_ply(out.ply, mesh);
  out.obj = (dir / "mesh.obj").string();
  out.obj_files = write_obj(out.obj, mesh);
  GlbOptions go;
  for (const auto& p : trajectory) go.trajectory_world.push_back(p.T_world_cam.translation());
  out.glb = (dir / "scene.glb").string();
  write_glb(out.glb, mesh, go);
  if (main_source == TextureSource::kEnhanced && mapper.has_texture(TextureSource::kRaw)) {
    out.glb_raw = (dir / "scene_raw.glb").string();
    write_glb(out.glb_raw, mapper.build_mesh(TextureSource::kRaw), go);
  }
  out.csv = (dir / "mapping.csv").string();
  write_mapping_csv(out.csv, stats);
  if (mesh_out) *mesh_out = std::move(mesh);
  return out;
}

}  // namespace seamesh
