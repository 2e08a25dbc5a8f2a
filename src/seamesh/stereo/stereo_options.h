#pragma once
// Options of depth from a rectified stereo pair (stereo_depth.h), settings
// keys StereoDepth.*. Keys, ranges and documentation: stereo_options.cc.
#include <string>

#include "seamesh/core/option_table.h"
#include "seamesh/core/settings.h"

namespace seamesh {

struct StereoOptions {
  // "auto": depth from the pair when the dataset has right images and no
  // depth; "on": from the pair always (a dataset's depth is then ground truth
  // only); "off": the dataset's depth.
  std::string enable = "auto";
  // OpenCV stereo calibration YAML of a raw (unrectified) pair; empty: the
  // LEFT.* / RIGHT.* keys when given, else the pair is already rectified.
  std::string calibration;
  // OpenCV StereoSGBM mode: "sgbm" (5 paths), "sgbm3way" (3 paths, faster), "hh" (8 paths).
  std::string matcher = "sgbm3way";
  // Disparity search range at full resolution, px: [min_disparity, min_disparity + num_disparities).
  int num_disparities = 64;
  int min_disparity = 0;
  // Matching block side at the matching resolution, px (odd).
  int block_size = 5;
  // Matching resolution = full / downscale (1 or 2); 2 upsamples guided by the left image.
  int downscale = 2;
  // Confidence: best cost must beat the second best by this many percent.
  int uniqueness_pct = 10;
  // Left-right check: largest difference of the two disparities, px at the matching resolution.
  int lr_max_diff_px = 1;
  // Speckle filter: regions smaller than this many pixels (matching resolution) whose
  // disparity differs from their surroundings by more than speckle_range_px are removed.
  int speckle_window_px = 60;
  double speckle_range_px = 1.0;
  // Confidence: mean |horizontal gradient| over the block, grey levels, below which a pixel has no depth.
  double min_texture = 1.5;
  // "clahe" (local contrast equalisation of both grey images) or "none".
  std::string preprocess = "clahe";
  double clahe_clip = 2.0;
  // Subpixel disparity: "sgbm" (SGBM's parabola fit only), "ssd" or "sad"
  // (a full-resolution block cost at whole disparities around SGBM's, fitted
  // by a parabola or a V, block_subpixel.h); window side, px; confidence
  // slope, grey levels per px (0 = no invalidation).
  std::string subpixel = "sgbm";
  int subpixel_window = 13;
  double subpixel_min_slope = 0.0;
  // Largest change the fit may make to SGBM's disparity, px; smoothing of the pair before it, px.
  double subpixel_max_change = 1.0;
  double subpixel_smooth = 1.0;
  // Gradient-based subpixel refinement after SGBM's parabola fit
  // (subpixel_refine.h): steps (0 = none: it costs several times the
  // matching, docs/results.md) and window side at full resolution, px.
  int refine_iterations = 0;
  int refine_window = 9;
  // Guided upsampling: a pixel whose grey level differs from every valid
  // low-resolution neighbour's by more than this has no depth.
  double guide_max_diff = 24.0;
  // Depth beyond this (disparity too small to be reliable) is invalid, m.
  double max_depth_m = 10.0;

  // Throws SettingsError naming the key of a bad value.
  void check() const;
};

// The declaration of the StereoDepth.* keys.
const OptionTable<StereoOptions>& stereo_option_table();

StereoOptions read_stereo_options(const Settings& s);

}  // namespace seamesh
