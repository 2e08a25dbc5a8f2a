#include "seamesh/mapping/mapping_options.h"

#include <fmt/format.h>

#include <cmath>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {
void require(bool ok, const char* field, const std::string& what) {
  if (!ok) throw SettingsError(fmt::format("Mapping.{}: {}", field, what));
}
}  // namespace

void MappingOptions::check() const {
  require(gftt_max_points >= 3, "gftt_max_points", "must be >= 3");
  require(gftt_quality > 0 && gftt_quality < 1, "gftt_quality", "must be in (0, 1)");
  require(gftt_min_distance_px >= 1, "gftt_min_distance_px", "must be >= 1");
  require(gftt_downsample == 1 || gftt_downsample == 2, "gftt_downsample", "must be 1 or 2");
  require(gftt_block_size >= 3 && gftt_block_size <= 15 && gftt_block_size % 2 == 1, "gftt_block_size",
          "must be odd in [3, 15]");
  require(fill_spacing_px >= 0, "fill_spacing_px", "must be >= 0");
  require(depth_window_radius_px >= 0 && depth_window_radius_px <= 5, "depth_window_radius_px",
          "must be in [0, 5]");
  require(min_depth_m > 0 && max_depth_m > min_depth_m, "min_depth_m",
          "need 0 < min_depth_m < max_depth_m");
  require(depth_min_valid_fraction > 0 && depth_min_valid_fraction <= 1, "depth_min_valid_fraction",
          "must be in (0, 1]");
  require(depth_edge_abs_m >= 0 && depth_edge_rel >= 0, "depth_edge_abs_m", "must be >= 0");
  require(lp_px > 0, "lp_px", "must be > 0");
  require(lv_m > 0, "lv_m", "must be > 0");
  require(lv_rel >= 0, "lv_rel", "must be >= 0");
  require(grazing_d >= 0 && grazing_d < 1, "grazing_d", "must be in [0, 1)");
  require(window_frames >= 1 && window_frames <= 1000, "window_frames", "must be in [1, 1000]");
  require(revisit_cell_m >= 0.01 && revisit_cell_m <= 10, "revisit_cell_m", "must be in [0.01, 10] m");
  require(min_dist_to_projected_px >= 0, "min_dist_to_projected_px", "must be >= 0");
  require(d_min_m >= 0 && d_min_rel >= 0, "d_min_m", "must be >= 0");
  require(occlusion_abs_m >= 0 && occlusion_rel >= 0, "occlusion_abs_m", "must be >= 0");
  require(fuse_observations >= 1 && fuse_observations <= 1000, "fuse_observations", "must be in [1, 1000]");
  require(std::abs(rolling_shutter_line_s) <= 1e-3, "rolling_shutter_line_s", "must be in [-1e-3, 1e-3] s/row");
  require(refine_sigma_t_m > 0 && refine_sigma_t_m <= 10, "refine_sigma_t_m", "must be in (0, 10] m");
  require(refine_sigma_r_deg > 0 && refine_sigma_r_deg <= 90, "refine_sigma_r_deg", "must be in (0, 90] degrees");
  require(texture_source == "enhanced" || texture_source == "raw" || texture_source == "both",
          "texture_source", "must be enhanced, raw or both");
  require(texel_density > 0 && texel_density <= 4, "texel_density", "must be in (0, 4]");
  require(texture_margin_px >= 0 && texture_margin_px <= 16, "texture_margin_px", "must be in [0, 16]");
  require(sharpness_weight >= 0, "sharpness_weight", "must be >= 0");
  require(texture_views >= 1 && texture_views <= 32, "texture_views", "must be in [1, 32]");
  require(texture_blend_power >= 0, "texture_blend_power", "must be >= 0");
  require(view_border_px >= 0, "view_border_px", "must be >= 0");
  require(bake_texels_per_frame >= 0, "bake_texels_per_frame", "must be >= 0");
  const double biggest_patch = lp_px * texel_density + 2.0 * texture_margin_px + 4.0;
  require(atlas_page_px >= 64 && atlas_page_px <= 16384 && atlas_page_px >= biggest_patch, "atlas_page_px",
          fmt::format("must be in [64, 16384] and hold a patch of lp_px * texel_density + margins ({:.0f})",
                      biggest_patch));
}

MappingOptions read_mapping_options(const Settings& s) {
  MappingOptions o;
  const auto D = [&](const char* k, double& v, double lo = -Settings::kInf, double hi = Settings::kInf) {
    v = s.get_double_or(std::string("Mapping.") + k, v, lo, hi);
  };
  const auto I = [&](const char* k, int& v, int lo, int hi) {
    v = s.get_int_or(std::string("Mapping.") + k, v, lo, hi);
  };
  I("gftt_max_points", o.gftt_max_points, 3, 100000);
  D("gftt_quality", o.gftt_quality, 1e-6, 0.999);
  D("gftt_min_distance_px", o.gftt_min_distance_px, 1, 1000);
  I("gftt_downsample", o.gftt_downsample, 1, 2);
  I("gftt_block_size", o.gftt_block_size, 3, 15);
  D("fill_spacing_px", o.fill_spacing_px, 0, 1000);
  I("depth_window_radius_px", o.depth_window_radius_px, 0, 5);
  D("min_depth_m", o.min_depth_m, 1e-6);
  D("max_depth_m", o.max_depth_m, 1e-6);
  D("depth_min_valid_fraction", o.depth_min_valid_fraction, 1e-6, 1);
  D("depth_edge_abs_m", o.depth_edge_abs_m, 0);
  D("depth_edge_rel", o.depth_edge_rel, 0);
  D("lp_px", o.lp_px, 1e-6);
  D("lv_m", o.lv_m, 1e-6);
  D("lv_rel", o.lv_rel, 0, 10);
  D("grazing_d", o.grazing_d, 0, 0.999);
  I("window_frames", o.window_frames, 1, 1000);
  o.revisit = s.get_bool_or("Mapping.revisit", o.revisit);
  o.fill_gaps = s.get_bool_or("Mapping.fill_gaps", o.fill_gaps);
  D("revisit_cell_m", o.revisit_cell_m, 0.01, 10);
  D("min_dist_to_projected_px", o.min_dist_to_projected_px, 0);
  D("d_min_m", o.d_min_m, 0);
  D("d_min_rel", o.d_min_rel, 0);
  D("occlusion_abs_m", o.occlusion_abs_m, 0);
  D("occlusion_rel", o.occlusion_rel, 0);
  I("fuse_observations", o.fuse_observations, 1, 1000);
  D("rolling_shutter_line_s", o.rolling_shutter_line_s, -1e-3, 1e-3);
  o.refine_poses = s.get_bool_or("Mapping.refine_poses", o.refine_poses);
  D("refine_sigma_t_m", o.refine_sigma_t_m, 1e-6, 10);
  D("refine_sigma_r_deg", o.refine_sigma_r_deg, 1e-6, 90);
  o.texture_source = s.get_choice_or("Mapping.texture_source", o.texture_source, {"enhanced", "raw", "both"});
  I("atlas_page_px", o.atlas_page_px, 64, 16384);
  D("texel_density", o.texel_density, 1e-3, 4);
  I("texture_margin_px", o.texture_margin_px, 0, 16);
  D("sharpness_weight", o.sharpness_weight, 0);
  I("texture_views", o.texture_views, 1, 32);
  D("texture_blend_power", o.texture_blend_power, 0);
  o.exposure_compensation = s.get_bool_or("Mapping.exposure_compensation", o.exposure_compensation);
  I("view_border_px", o.view_border_px, 0, 1000);
  D("bake_texels_per_frame", o.bake_texels_per_frame, 0);
  try {
    o.check();
  } catch (const SettingsError& e) {
    throw SettingsError(fmt::format("{} (settings {})", e.what(), s.source()));
  }
  return o;
}

}  // namespace seamesh
