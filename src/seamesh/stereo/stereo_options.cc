#include "seamesh/stereo/stereo_options.h"

namespace seamesh {

const OptionTable<StereoOptions>& stereo_option_table() {
  using S = StereoOptions;
  using R = OptionRange;
  static const OptionTable<S> table = [] {
    OptionTable<S> t("Stereo depth",
                     "Read by `run` and `eval depth` on stereo datasets (right images). Depth comes from OpenCV's "
                     "semi-global matching on the rectified pair, with a left-right check, a speckle filter, "
                     "subpixel refinement and confidence invalidation; `Camera.bf` (required) gives depth = bf / disparity and the "
                     "tracker's close/far split (`ThDepth`). A raw pair is rectified once (maps cached) from "
                     "ORB-SLAM2's `LEFT.*` / `RIGHT.*` keys, read as ORB-SLAM2 writes them, or from "
                     "`StereoDepth.calibration`.");
    t.choice("StereoDepth.enable", &S::enable, {"auto", "on", "off"},
             "`auto`: depth from the pair when the dataset has right images and no depth images; `on`: from the "
             "pair always (the dataset's depth is then ground truth for `eval depth` only); `off`: the dataset's "
             "depth.");
    t.text("StereoDepth.calibration", &S::calibration, "path",
           "An OpenCV stereo calibration YAML (K1|M1, D1, K2|M2, D2, R, T; optionally R1 R2 P1 P2) of a raw pair, "
           "relative to the settings file or absolute; rectified once, maps cached. Empty: ORB-SLAM2's `LEFT.*` / "
           "`RIGHT.*` keys when given, else the pair is taken as rectified. `Camera.fx` .. `Camera.cy` must be "
           "the rectified left camera's, as ORB-SLAM2 requires.");
    t.choice("StereoDepth.matcher", &S::matcher, {"sgbm", "sgbm3way", "hh"},
             "OpenCV StereoSGBM mode: 5 paths (`sgbm`), 3 paths (`sgbm3way`, fastest) or 8 paths (`hh`).");
    t.integer("StereoDepth.num_disparities", &S::num_disparities, R::closed(16, 512), "px",
              "Disparity search range at full resolution; a multiple of 16 (times downscale). The nearest depth "
              "seen is bf / (min_disparity + num_disparities).")
        .rule("a multiple of 16 x downscale, in [16, 512]");
    t.integer("StereoDepth.min_disparity", &S::min_disparity, R::closed(0, 256), "px",
              "Smallest disparity searched, at full resolution (a multiple of downscale).");
    t.integer("StereoDepth.block_size", &S::block_size, R::closed(1, 11), "px",
              "Matching block side at the matching resolution.")
        .rule("odd, in [1, 11]");
    t.integer("StereoDepth.downscale", &S::downscale, R::closed(1, 2), "-",
              "Match at full resolution (1) or half (2), then upsample the disparity guided by the left image.");
    t.integer("StereoDepth.uniqueness_pct", &S::uniqueness_pct, R::closed(0, 50), "%",
              "Confidence: a pixel keeps its disparity only when its best cost beats every other by this margin.");
    t.integer("StereoDepth.lr_max_diff_px", &S::lr_max_diff_px, R::closed(0, 8), "px",
              "Left-right consistency: the largest difference between the left and right disparity maps "
              "(matching resolution).");
    t.integer("StereoDepth.speckle_window_px", &S::speckle_window_px, R::closed(0, 10000), "px",
              "Speckle filter: connected regions smaller than this (matching resolution) are removed; 0 = off.");
    t.real("StereoDepth.speckle_range_px", &S::speckle_range_px, R::closed(0.0625, 16), "px",
           "Speckle filter: neighbours within this disparity belong to one region.");
    t.real("StereoDepth.min_texture", &S::min_texture, R::closed(0, 255), "grey levels",
           "Confidence: pixels whose mean absolute horizontal gradient over the block is below this get no "
           "depth (flat water, haze).");
    t.choice("StereoDepth.preprocess", &S::preprocess, {"clahe", "none"},
             "The pair as matched: `clahe` equalises local contrast of both grey images (haze flattens it), "
             "`none` matches the grey images as they are.");
    t.real("StereoDepth.clahe_clip", &S::clahe_clip, R::closed(0.5, 40), "-", "CLAHE clip limit (`clahe`).");
    t.choice("StereoDepth.subpixel", &S::subpixel, {"sgbm", "ssd", "sad"},
             "Subpixel disparity: `sgbm`, SGBM's own parabola fit, which is biased towards whole pixels of the "
             "matching resolution; `ssd`, the sum of squared "
             "differences on the full-resolution raw grey pair at the whole disparities around SGBM's, fitted by a "
             "parabola, which the images' noise does not bias; `sad`, the sum of absolute differences fitted by a V "
             "(equiangular), which the noise biases away from whole pixels. `ssd` and `sad` add to the stage's "
             "time (docs/results.md); off by default for that.");
    t.integer("StereoDepth.subpixel_window", &S::subpixel_window, R::closed(3, 31), "px",
              "Window side of the `ssd` / `sad` subpixel fit, full resolution: larger averages more noise (haze, "
              "low light), smaller follows slanted surfaces and edges more closely.")
        .rule("odd, in [3, 31]");
    t.real("StereoDepth.subpixel_min_slope", &S::subpixel_min_slope, R::closed(0, 64), "grey levels",
           "Confidence of the `ssd` / `sad` fit: a pixel whose cost curve says the images change by less than this "
           "along the row (the rms gradient for `ssd`, the mean absolute one for `sad`) gets no depth; 0 keeps "
           "every pixel. Raise it to drop weakly "
           "textured depth at the price of coverage.");
    t.real("StereoDepth.subpixel_max_change", &S::subpixel_max_change, R::closed(0.1, 2), "px",
           "The `ssd` / `sad` fit keeps SGBM's disparity where it would move it further than this: in haze the "
           "full-resolution cost is noisier than SGBM's half-resolution, path-smoothed one, and a larger change "
           "is more often a wrong minimum than a correction.");
    t.real("StereoDepth.subpixel_smooth", &S::subpixel_smooth, R::closed(0, 4), "px",
           "Gaussian sigma by which both grey images are smoothed before the `ssd` / `sad` fit (0 = none): it "
           "lowers the noise the fit sees and does not move the minimum; raise it for noisy or hazy images.");
    t.integer("StereoDepth.refine_iterations", &S::refine_iterations, R::closed(0, 10), "-",
              "Subpixel refinement after SGBM's parabola fit: warp-and-solve steps of a 1-D Lucas-Kanade fit on "
              "the full-resolution raw grey pair: it removes SGBM's bias towards whole pixels and the half-resolution "
              "quantisation, at several times the cost of the matching; 0 = SGBM's parabola fit only.");
    t.integer("StereoDepth.refine_window", &S::refine_window, R::closed(3, 31), "px",
              "Window side of the subpixel refinement, full resolution.")
        .rule("odd, in [3, 31]");
    t.real("StereoDepth.guide_max_diff", &S::guide_max_diff, R::closed(1, 255), "grey levels",
           "Guided upsampling (downscale 2): a pixel unlike every valid neighbour of the coarse map gets no "
           "depth.");
    t.real("StereoDepth.max_depth_m", &S::max_depth_m, R::above(0), "m",
           "Depth beyond this is invalid: its disparity is too small to be reliable.");
    t.cross_check([](const S& o) {
      auto require_odd = [](const char* key, int v) {
        if (v % 2 == 0) throw SettingsError(fmt::format("key 'StereoDepth.{}' must be odd, got {}", key, v));
      };
      require_odd("block_size", o.block_size);
      require_odd("subpixel_window", o.subpixel_window);
      require_odd("refine_window", o.refine_window);
      if (o.num_disparities % (16 * o.downscale) != 0)
        throw SettingsError(fmt::format("key 'StereoDepth.num_disparities' must be a multiple of {} (16 x "
                                        "StereoDepth.downscale), got {}",
                                        16 * o.downscale, o.num_disparities));
      if (o.min_disparity % o.downscale != 0)
        throw SettingsError(fmt::format("key 'StereoDepth.min_disparity' must be a multiple of StereoDepth.downscale "
                                        "({}), got {}",
                                        o.downscale, o.min_disparity));
    });
    return t;
  }();
  return table;
}

void StereoOptions::check() const { stereo_option_table().check(*this); }

StereoOptions read_stereo_options(const Settings& s) { return stereo_option_table().read(s); }

}  // namespace seamesh
