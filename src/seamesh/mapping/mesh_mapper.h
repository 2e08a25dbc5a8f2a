#pragma once
// The mesh mapper (paper: "Dense 3D Mesh Mapping"): per frame it samples GFTT
// corners with depth (and the near side of depth edges, so a surface is
// meshed up to its silhouette), triangulates them together with the projected vertices
// of a sliding window of recent frames (2D Delaunay), rejects outlier
// triangles (eq. 1-3) and samples that duplicate the surface (eq. 4), adds
// the new triangles to the global mesh, and textures every triangle from its
// best views while it is in the window.
//
// Bounded by design: the window is the set of triangles seen in the last N
// frames (a triangle not seen for N frames leaves it and is final), and the
// image store holds the last N frames' images. A triangle's texture comes
// from its best-scored views (frontal, close, sharp: MappingOptions::
// texture_views of them) while it is in the window: each is blended into
// the triangle's atlas patch (a running weighted mean laid out on the best
// view) when its image leaves the window, a bounded number of texels per
// frame (MappingOptions::bake_texels_per_frame) so no frame pays for a
// burst of copies. A patch starts again only for a clearly better view (25%
// higher score with one view, 25% higher resolution with several, 25% higher
// score again for a triangle back from a revisit). So the
// per-frame cost depends on what the camera saw recently, never on the size of the
// global map, and no image older than N frames is kept.
//
// Revisits (MappingOptions::revisit): final triangles are kept in a voxel
// index by centroid; a frame whose depth image sees one of those voxels (or
// its neighbour) brings back into the window their triangles it sees, which
// leave again N frames after it last saw them, so a surface seen again (an
// overlapping survey swath, a loop) is extended and re-textured with a
// clearly better view instead of meshed a second time over itself. The
// lookup costs the voxels the frame sees, not the size of the map, and
// update_poses() moves the index with the anchors.
//
// Anchoring: every vertex is stored in the frame of the keyframe (anchor) it
// was made in; update_poses() moves the vertices of re-optimised anchors.
// After a loop closure both copies of a surface laid twice (once before the
// drift, once after) lie on one surface again; merge_duplicate_surfaces()
// keeps one (surface_merge.h).
//
// The parts: texture_scheduler.h (views, image store, bakes),
// final_face_index.h (the revisit index), exposure.h (exposure gain).
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/mesh.h"
#include "seamesh/core/pose.h"
#include "seamesh/mapping/mapping_options.h"
#include "seamesh/mapping/texture_scheduler.h"

namespace seamesh {

struct MapperInput {
  int frame_index = -1;
  double stamp_s = 0.0;
  cv::Mat color;      // enhanced image, BGR8, raw (distorted) geometry; sampling and default texture
  cv::Mat color_raw;  // the unenhanced raw image, BGR8; may be empty (then color is used for "raw")
  cv::Mat depth_m;    // CV_32F metres, NaN = none, registered to the raw image
  Pose T_world_cam = Pose::Identity();  // at the colour image's time (stamp_s)
  // Pose at the depth image's time. Kinect-style sensors capture depth up to
  // some milliseconds away from colour (RgbdFrame::depth_stamp_s); during a fast
  // rotation that is several pixels, and back-projecting depth with the
  // colour pose bends the mesh off the surface. When set, depth is
  // back-projected and tested for occlusion with it, and colour (texture
  // views, vertex colours) is taken with T_world_cam. Unset (default): the
  // two images are taken as simultaneous. With external poses
  // map_with_poses fills it from the trajectory at depth_stamp_s; the
  // pipeline, which has colour-time poses only, may fill it with
  // depth_time_pose() (mapping/pose_interpolation.h, constant velocity).
  std::optional<Pose> T_world_cam_depth;
  // The camera's body velocity during this frame (camera frame; see
  // render/rolling_shutter.h for the convention), used only with
  // MappingOptions::rolling_shutter_line_s != 0: each row of the colour and
  // depth images is then taken at its own pose. With external poses
  // map_with_poses fills it from the trajectory around stamp_s; the pipeline
  // may fill it with camera_velocity() from the previous and current poses.
  Eigen::Vector3d omega_cam_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_cam_m_s = Eigen::Vector3d::Zero();
  // The keyframe the vertices of this frame are anchored to, and its pose.
  // With external poses each frame is its own anchor (anchor_id = frame_index,
  // T_world_anchor = T_world_cam).
  int anchor_id = -1;
  Pose T_world_anchor = Pose::Identity();
};

// One row of mapping.csv.
struct MappingFrameStats {
  int frame = -1;
  double stamp = 0.0;
  double time_ms = 0.0;     // wall time of integrate()
  double cpu_ms = 0.0;      // CPU time of integrate() on its thread (robust to a loaded machine)
  int sampled = 0;          // GFTT corners selected (after the min-distance rules)
  int rejected_depth = 0;   // corners without a robust depth (invalid or depth edge)
  int rejected_plane = 0;   // corners inside a projected triangle and within d_min of its plane (eq. 4)
  int new_points = 0;       // corners passed on to the triangulation
  int kept = 0;             // new triangles added to the map
  int rejected_2d = 0;      // eq. 1
  int rejected_edge_3d = 0; // eq. 2
  int rejected_angle = 0;   // eq. 3
  int rejected_overlap = 0; // would re-cover a visible window face on the same surface
  int rejected_sliver = 0;  // with an angle under MappingOptions::min_angle_deg
  int filled = 0;           // faces that closed holes and notches of the window mesh (close_holes, close_notches_angle_deg)
  int window_vertices = 0;  // window vertices visible in this frame
  int window_triangles = 0; // triangles in the sliding window
  int revisited = 0;        // final faces brought back into the window (MappingOptions::revisit)
  size_t vertices = 0;      // global mesh size after this frame
  size_t triangles = 0;
  // MappingOptions::refine_poses: model points used, and the correction of
  // the predicted pose (0 when the refinement was off or refused).
  int refine_points = 0;
  double refine_mm = 0.0;
  double refine_deg = 0.0;
  // The colour-time pose the frame was mapped with (refined, or as given).
  Pose T_world_cam = Pose::Identity();
};

// Header line and one row of mapping.csv (no newline).
std::string mapping_csv_header();
std::string mapping_csv_row(const MappingFrameStats& s);

// What merge_duplicate_surfaces() did.
struct SurfaceMergeStats {
  int faces_checked = 0;     // faces looked at (near the moved anchors)
  int faces_duplicated = 0;  // of those, faces with a copy of another time
  int faces_removed = 0;
  int faces_retextured = 0;  // kept faces at the seam, back in the window to be re-textured and extended
  double ms = 0;             // wall time
};

class MeshMapper {
 public:
  // Throws SettingsError when options.check() fails.
  MeshMapper(const PinholeCamera& camera, const MappingOptions& options);
  ~MeshMapper();
  MeshMapper(MeshMapper&&) noexcept;
  MeshMapper& operator=(MeshMapper&&) noexcept;

  // Adds one frame. Throws seamesh::Error naming the frame when an image is
  // empty, of the wrong type or not of the camera's size.
  MappingFrameStats integrate(const MapperInput& input);

  // New poses of anchors (keyframes) after bundle adjustment or loop closure:
  // every vertex anchored to one of them moves rigidly with it. Unknown ids
  // are ignored, and so are unchanged poses. Cost: the vertices and faces of
  // the anchors that moved.
  // Every vertex of a moved anchor, and every face with such a vertex (in
  // the index of final faces too), moves at once.
  void update_poses(const std::map<int, Pose>& T_world_anchor);

  // After a loop closure moved anchors (update_poses): where two copies of
  // one surface overlap (faces made more than window_frames frames apart,
  // within MappingOptions::merge_distance_m of each other's plane, normals
  // within merge_max_angle_deg, overlapping along the normal), the sheet
  // with the better texture (view score) is kept and the other's faces that
  // it covers are removed: from the mesh, the window, the index of final
  // faces and the texture scheduler. The kept faces at the seam come back
  // into the window with a revisit's re-texturing rule, so the next frames
  // that see them re-texture them from a clearly better view and extend
  // them. Looks at the faces with a vertex of `moved_anchor_ids` and the
  // window and final faces in the voxels near them; empty ids (or
  // MappingOptions::revisit off, which keeps no index): every face. Unknown
  // ids are ignored.
  SurfaceMergeStats merge_duplicate_surfaces(const std::vector<int>& moved_anchor_ids);

  // The whole mesh so far (final triangles and those still in the window),
  // world frame. Texture from the enhanced or raw images; a source that was
  // not kept (MappingOptions::texture_source) gives the mesh with vertex
  // colours only. Window triangles are textured from their best view so far,
  // on a copy, so the mapper can go on.
  TexturedMesh build_mesh(TextureSource source = TextureSource::kEnhanced) const;

  // Whether a texture source is kept.
  bool has_texture(TextureSource source) const;
  // Final atlas pages leave memory (texture_scheduler.h): into files in
  // `dir` when set (it must exist and outlive the meshes build_mesh gives,
  // which refer to them), else kept encoded in memory.
  void set_atlas_spill_dir(const std::string& dir);
  size_t atlas_pages() const;
  size_t final_atlas_pages() const;
  size_t num_vertices() const;
  size_t num_triangles() const;  // not counting removed ones
  const MappingOptions& options() const;
  const PinholeCamera& camera() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace seamesh
