#pragma once
// Every threshold of the mesh mapper, with its documented default.
//
// The paper (Dense 3D Mesh Mapping) publishes no values; the defaults below
// were chosen by measurement on tum_fr1_rpy_150 with ground-truth poses
// (see mapping_bench and `seamesh eval map`) and kept in physical units that
// transfer to other RGB-D sensors (pixels of a ~500 px focal length camera,
// metres at 0.5-5 m range). Settings keys are `Mapping.<field name>`.
#include <string>

#include "seamesh/core/settings.h"

namespace seamesh {

struct MappingOptions {
  // --- Point sampling: Shi-Tomasi (GFTT) corners on the enhanced grey image.
  // Most new points sampled per frame.
  int gftt_max_points = 400;
  // A corner is kept when its min-eigenvalue response exceeds this fraction
  // of the frame's strongest response (OpenCV's qualityLevel).
  double gftt_quality = 0.005;
  // Minimum distance between sampled points, pixels (full resolution).
  double gftt_min_distance_px = 10.0;
  // Corner response computed on the image downsampled by this factor (1 or
  // 2): 2 keeps sampling well under a millisecond at 640x480 and still finds
  // the corners that matter at a 10 px spacing.
  int gftt_downsample = 2;
  // Sobel/box window of the corner response (at the downsampled scale).
  int gftt_block_size = 3;
  // Fill spacing, pixels: where there are no corners (textureless walls,
  // sand, motion blur), points are still sampled this far apart, so the
  // surface is meshed; 0 = corners only (the paper's sampling). On
  // tum_fr1_rpy_150 (GT poses) corners alone cover 14% of a frame's valid
  // depth, 20 px fill 43%; over the sequence 16 px gives 92% median
  // coverage (82% pooled) at 4.7k vertices, 20 px 88% (80%) at 4.0k.
  double fill_spacing_px = 16.0;

  // --- Depth at a sample: median over a (2r+1)^2 window at the raw pixel.
  int depth_window_radius_px = 2;
  // Valid depth range, metres.
  double min_depth_m = 0.1;
  double max_depth_m = 10.0;
  // Fraction of the window that must hold valid depth.
  double depth_min_valid_fraction = 0.6;
  // Depth edge: the sample is dropped when the window's depth spread
  // (max - min) exceeds depth_edge_abs_m + depth_edge_rel * median.
  double depth_edge_abs_m = 0.02;
  double depth_edge_rel = 0.03;

  // --- Triangle rejection (paper eq. 1-3).
  // eq. 1: longest edge in the (undistorted) image, pixels.
  double lp_px = 60.0;
  // eq. 2: longest 3D edge, metres: the limit is max(lv_m, lv_rel * z), z
  // the depth of the triangle's centroid. The absolute part is the paper's
  // rule near the camera; the relative part keeps it from rejecting every far
  // triangle (a 20 px edge is 0.2 m at 5 m for fx 525), since an AUV sees the
  // seabed 1-10 m away. lv_rel 0.08 leaves scenes within 1.5 m unchanged.
  double lv_m = 0.12;
  double lv_rel = 0.08;
  // eq. 3: |v_c . n| < d rejects a triangle seen at a grazing angle
  // (0.17 = 80 degrees between the view ray and the normal).
  double grazing_d = 0.17;

  // --- Sliding window (eq. 4).
  // Frames whose triangles are projected into the new frame (paper N = 25).
  int window_frames = 25;
  // New samples must be at least this far from projected window vertices, px.
  double min_dist_to_projected_px = 10.0;
  // eq. 4: a sample inside a projected triangle is kept only if its distance
  // to the triangle's plane exceeds d_min_m + d_min_rel * depth.
  double d_min_m = 0.03;
  double d_min_rel = 0.02;
  // A window vertex is hidden in the new frame when it lies behind the
  // measured depth by more than occlusion_abs_m + occlusion_rel * depth.
  double occlusion_abs_m = 0.05;
  double occlusion_rel = 0.03;

  // --- Revisits. A face not seen for window_frames frames leaves the window
  // (final) and goes into a spatial index of the final mesh (voxels of
  // revisit_cell_m, by centroid). Each frame looks up the voxels its depth
  // image sees (a sample every 16 px) and brings their final faces back
  // into the window, so a surface seen again is extended and re-textured
  // instead of meshed a second time over itself; the lookup costs what the
  // frame sees, not the map's size. false: the paper's sliding window only
  // (a revisited surface gets a second layer).
  bool revisit = true;
  double revisit_cell_m = 0.2;
  // Gap filling: a triangle of the re-triangulation made of window vertices
  // only (all inside the image, not a face yet) is added too when it passes
  // eq. 1-3 and does not duplicate the window surface, so gaps left between
  // faces made from different views close. false: only triangles with a new
  // point are added (the paper's rule). On tum_fr1_rpy_150 (GT poses,
  // revisits on) coverage 91.5 -> 93.4 %, SSIM 0.632 -> 0.648, PSNR 18.77
  // -> 18.92 dB; on the demo's dive 89.1 -> 91.8 %, SSIM 0.760 -> 0.793.
  // Off by default for its cost: +8.8 % instructions per frame (callgrind;
  // a third testing candidate triangles, the rest texturing what it adds),
  // which would leave the 4 ms per-frame budget without margin on this
  // 2-core machine.
  bool fill_gaps = false;

  // --- Depth fusion.
  // A window vertex seen again, with a measured depth within d_min of where
  // it is predicted, moves to the mean of up to this many observations
  // (each on the ray that sees it); 1 = off (a vertex stays where its first
  // frame put it). On tum_fr1_rpy_150 (GT poses, views held out) 5 takes the
  // median depth error from 1.69 to 1.34 cm for -0.1 dB PSNR; 10 gives
  // 1.22 cm but -0.4 dB, 20 1.12 cm and -0.7 dB (the average of inconsistent
  // frames is sharp in none of them).
  int fuse_observations = 5;

  // --- Rolling shutter.
  // Row-to-row exposure delay of the camera, seconds (0: global shutter, the
  // default; a sensor property, like Tracking.rolling_shutter_line_s). When
  // set, and the frame carries its velocity (MapperInput::omega_cam_rad_s,
  // v_cam_m_s), a sample is back-projected with its row's pose and a map
  // point is projected to the row that sees it, for geometry and texture.
  double rolling_shutter_line_s = 0.0;

  // --- Pose refinement (mapping/pose_refiner.h), for external poses with
  // their own error (DVL/INS or odometry drift). Before a frame is lifted,
  // its given pose, corrected as the previous frame's was, is aligned to the
  // window's vertices: point-to-plane ICP against the frame's depth plus the
  // vertices' grey values against the image, with a prior of
  // refine_sigma_t_m / refine_sigma_r_deg on the correction. The mapped
  // trajectory (MappingFrameStats::T_world_cam, trajectory.tum) is then the
  // refined one, and `eval map` renders the views there. On tum_fr1_rpy_150
  // (mapping_bench --drift D, ground truth times a random walk of D mm and
  // D/20 deg per sqrt(s)): D = 20 (poses 111 mm RMS off) PSNR 13.00 ->
  // 17.38 dB, median depth error 4.03 -> 0.60 cm (seeds 1-3: 11.6-13.5 ->
  // 17.1-17.4 dB, 3.0-6.4 -> 0.58-0.60 cm); D = 50 (277 mm) 10.75 -> 16.56
  // dB, 8.81 -> 0.63 cm. With the accurate ground truth itself it costs:
  // 18.77 -> 17.41 dB (depth error 1.18 -> 0.53 cm), as the depth and the
  // mocap poses disagree by a few cm, and the refined poses wander (74 mm
  // RMS) to where the depth agrees. Off by default; +27 % instructions
  // per frame (callgrind), about +1 ms. `seamesh run` ignores it (its poses
  // are the tracker's).
  bool refine_poses = false;
  double refine_sigma_t_m = 0.02;
  double refine_sigma_r_deg = 1.0;

  // --- Texturing.
  // "enhanced" (default), "raw" or "both" (two atlases with the same layout).
  std::string texture_source = "enhanced";
  // Atlas page width and height, texels.
  int atlas_page_px = 2048;
  // Texels per undistorted image pixel of the best view (1 = native
  // resolution, what keeps marker text readable).
  double texel_density = 1.0;
  // Image context copied around each triangle's patch, texels, so bilinear
  // filtering and mip-mapping at its edges never read another patch (seams).
  int texture_margin_px = 2;
  // View score = |cos(view angle)| * (fx / depth) * sharpness^sharpness_weight,
  // sharpness = mean |Laplacian| of the frame. 0 ignores motion blur.
  double sharpness_weight = 1.0;
  // Texels of texture patches sampled into the atlas per frame at most (0 =
  // no limit; a view blended into a patch counts its whole box). A frame's
  // views are due when it leaves the window; the first frames of a sequence
  // own ~1000 patches (~4 M texels, 75+ ms), so the work is spread over the
  // next frames, and the image store holds up to 4 extra frames meanwhile
  // (a frame more than 4 behind is blended whole).
  double bake_texels_per_frame = 150000;
  // Views blended into a triangle's texture (1 = its best view only). Each
  // texel is the running weighted mean of what up to this many views show
  // at it (colour fusion, as in a TSDF; the least-squares colour when views
  // disagree by noise, blur or small misregistration), weight
  // score^texture_blend_power (score as sharpness_weight below): while a
  // face is seen its best-scored views wait in the image store, and each is
  // blended into its patch when its image leaves the store. On
  // tum_fr1_rpy_150 (GT poses) 3 views take PSNR from 18.25 to 19.01 dB
  // (held-out views 18.39 -> 18.84) and SSIM 0.614 -> 0.638 for ~+0.9 ms
  // CPU a frame (mapping_bench, loaded machine: 3.22 -> 4.13 ms); 4: 19.00
  // (18.99), 6: 19.25 (19.25), 8: 19.36 (19.29) dB, but 6 costs ~+4 ms.
  // Weight power 0 (plain mean) or 1 differ by < 0.05 dB; 1 keeps the
  // sharpest views dominant. The default is 2: 18.75 dB (held-out 18.52),
  // SSIM 0.623, for +7-12% CPU over one view in back-to-back runs
  // (3 views: +20-35%), which keeps the 4 ms budget with margin.
  int texture_views = 2;
  double texture_blend_power = 1.0;
  // Exposure compensation: each frame's colours are scaled to the map's
  // exposure (the median ratio of the window's vertex colours to the
  // frame's colours at those vertices) before they texture the mesh, so
  // auto-exposure and gain changes do not show as patches of different
  // brightness. Off by default: on tum_fr1_rpy_150 it lowers PSNR (3 views:
  // 19.01 -> 18.9 dB, held out 18.84 -> 18.6), as each real frame is
  // compared at its own exposure and the map is held at the first frame's.
  bool exposure_compensation = false;
  // A view is a texture candidate only if the triangle's raw projection lies
  // this far inside the image, pixels.
  int view_border_px = 3;

  // Throws SettingsError naming the field when a value is unusable.
  void check() const;
  bool texture_enhanced() const { return texture_source != "raw"; }
  bool texture_raw() const { return texture_source != "enhanced"; }
};

// Reads Mapping.* keys (the field names above), defaults where absent.
// Throws SettingsError naming the key on a bad value.
MappingOptions read_mapping_options(const Settings& s);

}  // namespace seamesh
