#include "seamesh/mapping/mapping_options.h"

#include <fmt/format.h>

#include <cmath>

#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"

namespace seamesh {
namespace {

using M = MappingOptions;
using R = OptionRange;

OptionTable<M> make_table() {
  OptionTable<M> t("Mapping",
                   "Read by `run`, `demo` and `map`. Keys are `Mapping.<field>` of `mapping/mapping_options.h`. "
                   "The defaults suit a camera with a focal length of about 500 px at 0.5-5 m range.");
  // Point sampling.
  t.integer("Mapping.gftt_max_points", &M::gftt_max_points, R::closed(3, 100000), "points",
            "Most new Shi-Tomasi (GFTT) points sampled per frame.");
  t.real("Mapping.gftt_quality", &M::gftt_quality, R::open(0, 1), "-",
         "Minimum corner response, as a fraction of the frame's strongest (OpenCV's qualityLevel).");
  t.real("Mapping.gftt_min_distance_px", &M::gftt_min_distance_px, R::closed(1, 1000), "px",
         "Minimum spacing between sampled points, at full resolution.");
  t.integer("Mapping.gftt_downsample", &M::gftt_downsample, R::closed(1, 2), "-",
            "The corner response is computed at 1/n resolution; 1 is slower and finer.");
  t.integer("Mapping.gftt_block_size", &M::gftt_block_size, R::closed(3, 15), "px",
            "Window of the corner response, at the downsampled scale.")
      .rule("odd, in [3, 15]");
  t.real("Mapping.fill_spacing_px", &M::fill_spacing_px, R::closed(0, 1000), "px",
         "Where there are no corners (sand, blur, bare walls) points are still sampled this far apart, so that "
         "flat areas get a mesh; 0 keeps corners only (the paper's sampling).");
  t.flag("Mapping.sample_silhouettes", &M::sample_silhouettes,
         "Also samples the near side of each depth edge (the silhouette of a box top or rock against the seabed "
         "behind), at the depth of the near surface, so that a surface is meshed up to its edge; the projected "
         "window vertices of a surface behind do not keep these samples away. Off: a sample whose depth window "
         "spans an edge is dropped, and the mesh stops a cell or more short of the edge.");
  // Depth at a sample.
  t.integer("Mapping.depth_window_radius_px", &M::depth_window_radius_px, R::closed(0, 5), "px",
            "The depth at a sample is the median over a (2r+1)^2 window.");
  t.real("Mapping.min_depth_m", &M::min_depth_m, R::above(0), "m", "Nearer depth is ignored.");
  t.real("Mapping.max_depth_m", &M::max_depth_m, R::above(0), "m",
         "Farther depth is ignored. Lower it for noisy far depth.")
      .rule("above min_depth_m");
  t.real("Mapping.depth_min_valid_fraction", &M::depth_min_valid_fraction, R::left_open(0, 1), "-",
         "Share of the depth window that must hold valid depth.");
  t.real("Mapping.depth_edge_abs_m", &M::depth_edge_abs_m, R::at_least(0), "m",
         "A sample at a depth edge is dropped: where the window's depth spread exceeds abs + rel x depth.");
  t.real("Mapping.depth_edge_rel", &M::depth_edge_rel, R::at_least(0), "-", "Relative part of the depth-edge test.");
  // Triangle rejection, paper eq. 1-3.
  t.real("Mapping.lp_px", &M::lp_px, R::above(0), "px",
         "Rejects triangles whose longest image edge is longer (paper eq. 1).");
  t.real("Mapping.lv_m", &M::lv_m, R::above(0), "m",
         "Rejects triangles whose longest 3D edge exceeds max(lv_m, lv_rel x centroid depth) (eq. 2).");
  t.real("Mapping.lv_rel", &M::lv_rel, R::closed(0, 10), "fraction of depth",
         "Relative part of eq. 2, so that far seabed (1-10 m for an AUV) is not all rejected; it leaves scenes "
         "within 1.5 m unchanged.");
  t.real("Mapping.grazing_d", &M::grazing_d, R::right_open(0, 1), "-",
         "Rejects triangles seen at a grazing angle, where |ray . normal| < d (0.17 is about 80 degrees) (eq. 3).");
  t.real("Mapping.min_angle_deg", &M::min_angle_deg, R::closed(0, 30), "deg",
         "Rejects new triangles with an angle under this (slivers: they texture badly, and the thin gaps beside "
         "them are closed by close_holes with better-shaped faces); 0 keeps them (the paper's eq. 1-3 only).");
  // Sliding window, eq. 4.
  t.integer("Mapping.window_frames", &M::window_frames, R::closed(1, 1000), "frames",
            "Recent frames whose triangles are projected into the new frame (the paper's N).");
  t.real("Mapping.min_dist_to_projected_px", &M::min_dist_to_projected_px, R::at_least(0), "px",
         "New samples must lie at least this far from projected window vertices.");
  t.real("Mapping.d_min_m", &M::d_min_m, R::at_least(0), "m",
         "A sample inside a projected triangle is kept only if it lies more than d_min_m + d_min_rel x depth off "
         "the triangle's plane (eq. 4).");
  t.real("Mapping.d_min_rel", &M::d_min_rel, R::at_least(0), "-", "Relative part of eq. 4.");
  t.real("Mapping.occlusion_abs_m", &M::occlusion_abs_m, R::at_least(0), "m",
         "A window vertex counts as hidden when it lies behind the measured depth by more than abs + rel x depth.");
  t.real("Mapping.occlusion_rel", &M::occlusion_rel, R::at_least(0), "-", "Relative part of the occlusion test.");
  // Revisits and gap filling.
  t.flag("Mapping.revisit", &M::revisit,
         "A triangle not seen for window_frames frames leaves the window (final) and goes into a voxel index of "
         "the final mesh. Each frame looks up the voxels its depth sees and brings back the final triangles whose "
         "vertices the measured depth confirms, so a surface seen again is extended and re-textured instead of "
         "meshed a second time over itself. false: the paper's sliding window only.");
  t.real("Mapping.revisit_cell_m", &M::revisit_cell_m, R::closed(0.01, 10), "m",
         "Voxel size of the index of final triangles.");
  t.real("Mapping.revisit_depth_abs_m", &M::revisit_depth_abs_m, R::at_least(0), "m",
         "A final triangle comes back only where each vertex in the image lies within abs + quad x depth^2 of "
         "the measured depth; abs takes the pose and calibration error. Raise it for poses less accurate than a "
         "motion-capture or a loop-closed trajectory (more faces come back instead of being meshed again).");
  t.real("Mapping.revisit_depth_quad", &M::revisit_depth_quad, R::at_least(0), "1/m",
         "The depth-noise part of the revisit test, times depth squared: 3 sigma of a Kinect-type sensor "
         "(sigma about 1.4e-3 x depth^2 m) by default; set it from the sensor's noise model (a stereo rig: 3 x "
         "disparity noise / (fx x baseline)).");
  t.flag("Mapping.revisit_correct", &M::revisit_correct,
         "A final triangle with a vertex off the measured depth by more than the revisit tolerance but within "
         "eq. 4's d_min also comes back: that vertex takes the frame's depth (its depth fusion restarts) and the "
         "triangle's texture restarts at its next view. false (default): such triangles stay final and the view "
         "is meshed again over them. true gives a lower depth error and a smaller mesh at some SSIM cost "
         "(docs/results.md); try it where revisits lay a second layer.");
  t.real("Mapping.merge_distance_m", &M::merge_distance_m, R::left_open(0, 1), "m",
         "After a loop closure moved keyframes, two triangles of different times (made more than window_frames "
         "frames apart) count as one surface laid twice when one lies within this distance of the other's plane "
         "and they overlap along its normal; the worse-textured copy is removed where the other covers it. Raise "
         "it when the corrected poses still leave the copies further apart (noisy depth, a coarse loop "
         "correction); lower it for thin structures whose two sides are closer than this.");
  t.real("Mapping.merge_max_angle_deg", &M::merge_max_angle_deg, R::open(0, 90), "deg",
         "Two triangles are copies of one surface only if their normals differ by less than this (either "
         "orientation); lower it to keep close surfaces that meet at an angle apart.");
  t.choice("Mapping.merge_keep", &M::merge_keep, {"score", "older"},
           "Which copy of a surface laid twice a merge keeps: `score`, the one whose textures have the higher view "
           "score (closer, more frontal, sharper views); `older`, the one made first. `older` suits maps whose "
           "later passes were textured with more drift than the first (docs/results.md).");
  t.flag("Mapping.fill_gaps", &M::fill_gaps,
         "Also add the triangles of the re-triangulation made of window vertices only, when they pass eq. 1-3 and "
         "do not duplicate the window surface, so gaps between faces made from different views close. Off by "
         "default for its cost (docs/results.md).");
  t.flag("Mapping.close_holes", &M::close_holes,
         "Each frame closes the small holes of the window mesh it sees: a cycle of boundary edges (at most "
         "close_holes_max_edges) around a region no face covers is cut into triangles, kept where they pass eq. 1-3 "
         "and the measured depth lies on them, so the gaps between faces made from different views close and the "
         "seabed has no cracks. Holes at occlusion edges or without depth stay open. false: the paper's mesh.");
  t.integer("Mapping.close_holes_max_edges", &M::close_holes_max_edges, R::closed(3, 64), "edges",
            "Longest boundary cycle close_holes fills; raise it for larger holes, at some cost per frame.");
  t.integer("Mapping.close_holes_every", &M::close_holes_every, R::closed(1, 100), "frames",
            "close_holes runs on every k-th frame only: a hole stays in view, and in the window, for many frames, so "
            "a sparser search finds nearly the same holes for a k-th of the cost.");
  t.flag("Mapping.close_holes_slivers", &M::close_holes_slivers,
         "Lets close_holes cut a hole into faces with an angle under min_angle_deg, when it closes that hole whole "
         "(so such a face has a face on each side and never lies on the border). The sliver rule leaves thin "
         "cracks between faces, and only thin faces close them; open, a crack shows as a dark line, which can cut "
         "through marker letters and digits. false: no face under min_angle_deg, and the cracks stay open.");
  t.real("Mapping.close_holes_length_factor", &M::close_holes_length_factor, R::closed(1, 4), "-",
         "A face that closes a hole may be longer than eq. 1 (lp_px) and eq. 2 (lv_m, lv_rel) allow, up to this "
         "many times their bounds, where the measured depth lies on it (within d_min at ten inner points, none at a "
         "depth edge; it must pass eq. 3 and cover nothing already covered, as every closing face). The length "
         "rules drop faces across depth edges, which this tests directly; where the samples lacked depth (Kinect "
         "holes, clutter, far seabed) they also leave holes on one surface that no shorter face can close. 1 = "
         "eq. 1-2 as for new faces.");
  t.real("Mapping.close_notches_angle_deg", &M::close_notches_angle_deg, R::closed(0, 120), "deg",
         "With close_holes: a boundary corner narrower than this in the image, where no face covers it, is the "
         "tip of a wedge-shaped gap (a crack that runs in from the border, which close_holes never sees as a "
         "hole, or a tooth of a ragged border) and is closed by one face, kept where it passes the tests of a "
         "closing face and the sliver rule; the gap is zipped corner by corner. Higher fills wider notches and "
         "rounds the border more. 0 = off.");
  // Depth fusion.
  t.integer("Mapping.fuse_observations", &M::fuse_observations, R::closed(1, 1000), "observations",
            "A window vertex seen again, with measured depth within d_min of where it is predicted, moves to the "
            "mean of up to this many observations along the rays that saw it; 1 = off.");
  // Rolling shutter.
  t.flag("Mapping.rolling_shutter", &M::rolling_shutter,
         "Model the camera's rolling shutter (Camera.rolling_shutter_line_s): each row is lifted and textured at "
         "its own pose, with the camera velocity from consecutive poses (the tracker's in `run`, the "
         "trajectory's in `map`), and `eval map` renders the views the same way. Off by default: on TUM data "
         "it trades depth accuracy and time for texture (docs/results.md).");
  // Pose refinement.
  t.flag("Mapping.refine_poses", &M::refine_poses,
         "For external poses with their own error (DVL/INS, odometry): each frame's pose, corrected as the "
         "previous frame's was, is aligned to the window's vertices before the frame is lifted (point-to-plane "
         "ICP on depth plus the vertices' grey values; mapping/pose_refiner.h). trajectory.tum then holds the "
         "refined poses. `run` ignores it (its poses are the tracker's).");
  t.real("Mapping.refine_sigma_t_m", &M::refine_sigma_t_m, R::left_open(0, 10), "m",
         "Prior on the translation of a frame's correction beyond the previous frame's.");
  t.real("Mapping.refine_sigma_r_deg", &M::refine_sigma_r_deg, R::left_open(0, 90), "deg", "Prior on its rotation.");
  // Texturing.
  t.choice("Mapping.texture_source", &M::texture_source, {"enhanced", "raw", "both"},
           "Which images texture the mesh. `both` writes two atlases with the same layout, for the viewer's "
           "enhanced/raw toggle; `run` and `demo` set it to `both` unless it is given, or no enhancement runs.");
  t.integer("Mapping.atlas_page_px", &M::atlas_page_px, R::closed(64, 16384), "texels",
            "Width and height of one atlas page.")
      .rule("in [64, 16384], at least lp_px x texel_density + 2 x texture_margin_px + 4");
  t.choice("Mapping.atlas_format", &M::atlas_format, {"jpeg", "png"},
           "How the atlas pages are stored (mesh_atlasK.jpg or .png, and inside the GLB): JPEG is lossy and far "
           "smaller on photographic texture (docs/results.md); PNG is lossless.");
  t.integer("Mapping.atlas_jpeg_quality", &M::atlas_jpeg_quality, R::closed(50, 100), "-",
            "JPEG quality of the atlas pages. JPEG's error at 80 is far below the map's own texture error; raise it "
            "for close inspection of fine detail, lower it to save bytes.");
  t.flag("Mapping.atlas_fill_gutters", &M::atlas_fill_gutters,
         "Fills the atlas texels that no face uses (gaps between patches, patches of re-textured faces, empty rows) "
         "with the colours of the patches around them before a page is encoded: far fewer JPEG bytes, and mipmaps "
         "that do not darken patch borders. false leaves them black.");
  t.real("Mapping.texel_density", &M::texel_density, R::left_open(0, 4), "texels per px",
         "Texels per pixel of a face's best view (its patch is laid out on that view's pixel grid, so a face gets at "
         "most texel_density^2 texels per image pixel it covers there, plus the margin); 1 is native and keeps "
         "marker text readable. Lower it only where the atlas must shrink: finer texels than the views resolve "
         "add bytes, not detail.");
  t.integer("Mapping.texture_margin_px", &M::texture_margin_px, R::closed(0, 16), "texels",
            "Image context copied around each patch, so that filtering and mipmaps show no seams.");
  t.real("Mapping.sharpness_weight", &M::sharpness_weight, R::at_least(0), "-",
         "View score = |cos(view angle)| x (fx / depth) x sharpness^weight, sharpness the frame's mean "
         "|Laplacian|; 0 ignores motion blur.");
  t.real("Mapping.bake_texels_per_frame", &M::bake_texels_per_frame, R::at_least(0), "texels",
         "Texels sampled into the atlas per frame at most (a view blended into a patch counts its box), so that no "
         "frame pays for many; the image store holds up to 4 extra frames meanwhile. 0 = no limit.");
  t.integer("Mapping.texture_views", &M::texture_views, R::closed(1, 32), "views",
            "Views blended into each triangle's texture: its best-scored views, each a running weighted mean as "
            "the view's image leaves the store (colour fusion, as in a TSDF); 1 = the best view only.");
  t.real("Mapping.texture_blend_power", &M::texture_blend_power, R::at_least(0), "-",
         "Exponent of the view score in the blend weight; 0 = plain mean.");
  t.flag("Mapping.exposure_compensation", &M::exposure_compensation,
         "Scales each frame's colours to the map's exposure (median ratio of the window's vertex colours to the "
         "frame's at those vertices) before texturing, so gain changes do not show as patches.");
  t.integer("Mapping.view_border_px", &M::view_border_px, R::closed(0, 1000), "px",
            "A view can texture a triangle only if the triangle projects at least this far inside the image.");
  t.cross_check([](const M& o) {
    if (!(std::abs(o.rolling_shutter_line_s) <= 1e-3))
      throw SettingsError("key 'Camera.rolling_shutter_line_s' must be in [-0.001, 0.001]");
    if (o.gftt_block_size % 2 != 1) throw SettingsError("key 'Mapping.gftt_block_size' must be odd");
    if (!(o.max_depth_m > o.min_depth_m))
      throw SettingsError("key 'Mapping.max_depth_m' must be above Mapping.min_depth_m");
    const double biggest_patch = o.lp_px * o.texel_density + 2.0 * o.texture_margin_px + 4.0;
    if (o.atlas_page_px < biggest_patch)
      throw SettingsError(fmt::format(
          "key 'Mapping.atlas_page_px' must hold a patch of lp_px x texel_density + margins ({:.0f} texels)",
          biggest_patch));
  });
  return t;
}

}  // namespace

const OptionTable<MappingOptions>& mapping_option_table() {
  static const OptionTable<MappingOptions> table = make_table();
  return table;
}

void MappingOptions::check() const { mapping_option_table().check(*this); }

AtlasEncoding MappingOptions::atlas_encoding() const {
  AtlasEncoding e;
  e.format = atlas_format == "png" ? AtlasEncoding::Format::kPng : AtlasEncoding::Format::kJpeg;
  e.jpeg_quality = atlas_jpeg_quality;
  return e;
}

MappingOptions read_mapping_options(const Settings& s) {
  MappingOptions o = mapping_option_table().read(s);
  const double line_s = read_camera_timing(s).rolling_shutter_line_s;
  o.rolling_shutter_line_s = o.rolling_shutter ? line_s : 0.0;
  return o;
}

}  // namespace seamesh
