#pragma once
// Every threshold of the mesh mapper. Each is declared once, with its key
// (`Mapping.<field>`), range, unit and documentation, in mapping_options.cc;
// `seamesh settings` prints them. The paper publishes no values; how the
// defaults were chosen is in docs/results.md.
#include <string>

#include "seamesh/core/mesh.h"
#include "seamesh/core/option_table.h"
#include "seamesh/core/settings.h"

namespace seamesh {

struct MappingOptions {
  // Point sampling: Shi-Tomasi (GFTT) corners on the enhanced grey image,
  // plus fill points where there are none.
  int gftt_max_points = 400;
  double gftt_quality = 0.005;
  double gftt_min_distance_px = 10.0;
  int gftt_downsample = 2;
  int gftt_block_size = 3;
  double fill_spacing_px = 16.0;
  bool sample_silhouettes = true;

  // Depth at a sample: median over a (2r+1)^2 window at the raw pixel.
  int depth_window_radius_px = 2;
  double min_depth_m = 0.1;
  double max_depth_m = 10.0;
  double depth_min_valid_fraction = 0.6;
  double depth_edge_abs_m = 0.02;
  double depth_edge_rel = 0.03;

  // Triangle rejection (paper eq. 1-3).
  double lp_px = 60.0;
  double lv_m = 0.12;
  double lv_rel = 0.08;
  double grazing_d = 0.17;
  double min_angle_deg = 10.0;

  // Sliding window (eq. 4) and occlusion.
  int window_frames = 25;
  double min_dist_to_projected_px = 10.0;
  double d_min_m = 0.03;
  double d_min_rel = 0.02;
  double occlusion_abs_m = 0.05;
  double occlusion_rel = 0.03;

  // Revisits: final faces the frame sees come back into the window.
  bool revisit = true;
  double revisit_cell_m = 0.2;
  double revisit_depth_abs_m = 0.025;
  double revisit_depth_quad = 0.0043;
  bool revisit_correct = false;
  // Merge of surfaces laid twice (MeshMapper::merge_duplicate_surfaces).
  double merge_distance_m = 0.05;
  double merge_max_angle_deg = 30.0;
  std::string merge_keep = "score";  // "score" or "older"
  // Gap filling with triangles of window vertices only.
  bool fill_gaps = false;
  // Hole closing: cycles of boundary edges of the window mesh in the image.
  bool close_holes = true;
  int close_holes_max_edges = 8;
  int close_holes_every = 1;
  bool close_holes_slivers = true;
  double close_holes_length_factor = 2.0;
  double close_notches_angle_deg = 90.0;

  // Depth fusion: observations averaged per vertex (1 = off).
  int fuse_observations = 5;

  // Whether the mapper models the camera's rolling shutter, and the
  // row-to-row delay it then uses, s (0: global shutter): the camera's
  // Camera.rolling_shutter_line_s (core/camera_settings.h) when enabled.
  bool rolling_shutter = false;
  double rolling_shutter_line_s = 0.0;

  // Pose refinement of external poses (mapping/pose_refiner.h).
  bool refine_poses = false;
  double refine_sigma_t_m = 0.02;
  double refine_sigma_r_deg = 1.0;

  // Texturing.
  std::string texture_source = "enhanced";  // "enhanced", "raw" or "both"
  int atlas_page_px = 2048;
  std::string atlas_format = "jpeg";  // "jpeg" or "png"
  int atlas_jpeg_quality = 80;
  bool atlas_fill_gutters = true;
  double texel_density = 1.0;
  int texture_margin_px = 2;
  double sharpness_weight = 1.0;
  double bake_texels_per_frame = 150000;
  int texture_views = 2;
  double texture_blend_power = 1.0;
  bool exposure_compensation = false;
  int view_border_px = 3;

  // Throws SettingsError naming the field when a value is unusable.
  void check() const;
  bool texture_enhanced() const { return texture_source != "raw"; }
  bool texture_raw() const { return texture_source != "enhanced"; }
  AtlasEncoding atlas_encoding() const;
};

// The declaration of every Mapping.* key.
const OptionTable<MappingOptions>& mapping_option_table();

// Reads Mapping.* keys (the field names above) and the camera's rolling
// shutter, defaults where absent. Throws SettingsError naming the key.
MappingOptions read_mapping_options(const Settings& s);

}  // namespace seamesh
