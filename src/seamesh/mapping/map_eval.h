#pragma once
// `seamesh eval map`: how big the mesh map is against a point-cloud and a
// voxel map of the same frames (the paper's Table II), and how faithful it
// is: the textured mesh rendered at real frames' poses against the real
// (undistorted) image and depth.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/mesh.h"
#include "seamesh/core/pose.h"
#include "seamesh/io/dataset.h"
#include "seamesh/core/rolling_shutter.h"
#include "seamesh/mapping/view_diagnostics.h"

namespace seamesh {

struct MapSizeReport {
  size_t mesh_vertices = 0, mesh_triangles = 0;
  uint64_t mesh_geometry_bytes = 0;  // as binary PLY: 15 bytes a vertex, 13 a triangle
  uint64_t mesh_texture_bytes = 0;   // the atlas pages as their files (mesh.atlas_encoding)
  std::string mesh_texture_format;   // "JPEG" or "PNG"
  size_t frames = 0;                 // frames whose depth makes the point cloud
  uint64_t cloud_points = 0;         // every valid depth pixel of those frames (ORB-SLAM2 dense)
  uint64_t cloud_bytes = 0;          // 15 bytes a point (xyz float + rgb)
  uint64_t voxels = 0;               // occupied voxels of voxel_m
  double voxel_m = 0.01;
  double points_per_vertex() const { return mesh_vertices ? double(cloud_points) / mesh_vertices : 0.0; }
};

// Counts the point cloud and voxels over `frames` (dataset indices with
// their T_world_cam). Throws what Dataset::load throws.
MapSizeReport map_size_report(const TexturedMesh& mesh, const Dataset& dataset, const PinholeCamera& camera,
                              const std::vector<size_t>& frames, const std::vector<Pose>& T_world_cam,
                              double voxel_m = 0.01);

// The shape of the mesh's triangles (issue 20's border check): how many
// faces have their smallest angle in each bin, and the slivers (smallest
// angle under 10 degrees), of which those with an edge that no other face
// shares lie on the mesh's border.
struct MeshShapeReport {
  static constexpr std::array<double, 8> kBinEdgesDeg{0, 5, 10, 20, 30, 40, 50, 60};
  std::array<size_t, 7> min_angle_faces{};  // faces with the smallest angle in [edge k, edge k + 1)
  size_t faces = 0, slivers = 0, border_slivers = 0;
  double sliver_share() const { return faces ? double(slivers) / faces : 0.0; }
};
MeshShapeReport mesh_shape_report(const TexturedMesh& mesh);

struct ViewFidelity {
  int frame = -1;
  double stamp_s = 0;         // the frame's (colour) stamp
  size_t valid_depth = 0;     // pixels with valid real depth (undistorted image)
  size_t covered_valid = 0;   // of those, covered by the rendered mesh
  double coverage = 0;        // covered_valid / valid_depth
  double psnr_db = 0;         // over covered pixels
  double ssim = 0;            // over covered pixels
  double median_depth_err_cm = 0;  // |rendered - real| over covered valid pixels
  double mean_depth_err_cm = 0;    // the same, mean
  double p90_depth_err_cm = 0;     // the same, 90th percentile
  // Mean brightness of the real image over the mean of the rendered one,
  // covered pixels: far from 1 where the sensor's exposure or white balance
  // changed between the texture's view and this one (a limit of PSNR that
  // no geometry fixes).
  double brightness_ratio = 1.0;
  // PSNR with the rendered image scaled by brightness_ratio: a diagnostic of
  // how much of the loss is exposure, not the figure of merit.
  double psnr_gain_db = 0;
  // PSNR over the covered pixels whose 3x3 neighbourhood is covered too: the
  // pixels on the mesh's outline are only partly covered (the real pixel
  // mixes the surface with what lies beside it). A diagnostic.
  double psnr_eroded_db = 0;
  // Where the uncovered valid-depth pixels lie, and where the colour error
  // of the covered ones sits (view_diagnostics.h).
  UncoveredBreakdown uncovered;
  ErrorSplit error_split;
};

struct FidelityReport {
  std::vector<ViewFidelity> views;
  // Medians over views; coverage also pooled over all pixels.
  double median_coverage = 0, pooled_coverage = 0, median_psnr_db = 0, median_ssim = 0;
  double median_depth_err_cm = 0;  // median over views of the per-view medians
  double median_psnr_gain_db = 0;  // median of ViewFidelity::psnr_gain_db
  double median_psnr_eroded_db = 0;  // median of ViewFidelity::psnr_eroded_db
  // The views' breakdowns and error splits summed (pixels of all views pooled).
  UncoveredBreakdown uncovered;
  ErrorSplit error_split;
};

// Renders `mesh` at each pose (undistorted pinhole of `camera`) and compares
// with frame `frames[i]` of the dataset, undistorted. Depth valid in
// [0.1, 10] m. T_world_cam are the poses at the colour images' stamps; when
// T_world_cam_depth is given (one per frame), depth and coverage are
// measured on a render at those poses (the depth images' stamps), so a
// sensor that captures the two images at different times is compared with
// each image at its own time. Throws Error when the lengths differ.
//
// rolling_shutter (empty, or one per frame): render each view as the
// rolling-shutter camera that took the real image saw the mesh (rows of the
// undistorted image stand for sensor rows), so a sheared real image is
// compared with a render sheared alike.
//
// views_dir (non-empty: an existing folder): each view's real image with its
// uncovered pixels painted by kind (paint_uncovered) is written there as
// uncovered_FRAME.png, beside the render as render_FRAME.png.
FidelityReport evaluate_fidelity(const TexturedMesh& mesh, const Dataset& dataset, const PinholeCamera& camera,
                                 const std::vector<size_t>& frames, const std::vector<Pose>& T_world_cam,
                                 const std::vector<Pose>& T_world_cam_depth = {},
                                 const std::vector<RollingShutter>& rolling_shutter = {},
                                 const std::string& views_dir = {});

// The dataset frames a list names, for `eval map --frames`: comma-separated
// tokens, each an index ("12") or an inclusive range ("0-99"), indices in
// [0, num_frames). Returns them increasing, each once. Throws Error naming
// the bad token (not a number or range, a range going down, an index past
// the dataset) or an empty list.
std::vector<size_t> parse_frame_list(const std::string& list, size_t num_frames);

// Human-readable tables of the reports.
std::string format_map_eval(const MapSizeReport& size, const MeshShapeReport& shape, const FidelityReport& fidelity);

}  // namespace seamesh
