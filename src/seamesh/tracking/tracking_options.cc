// The declaration of every tracking setting: ORB-SLAM2's keys (ORBextractor.*,
// ThDepth, Camera.bf) with their meaning there, and Tracking.<field>.
#include <fmt/format.h>

#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/tracking/tracker.h"

namespace seamesh {
namespace {

using T = TrackingOptions;
using R = OptionRange;
using tracking::LocalBaOptions;
using tracking::LocalMappingOptions;
using tracking::LoopClosingOptions;
using tracking::OrbOptions;

OptionTable<T> make_table() {
  OptionTable<T> t("Tracking",
                   "Read by `run`, `demo` and `track`. The ORB-SLAM2 keys (`ORBextractor.*`, `ThDepth`, "
                   "`Camera.bf`) mean what they mean in ORB-SLAM2; the others are `Tracking.<field>` of "
                   "`TrackingOptions` (`tracking/tracker.h`), `Tracking.ba_<field>` for the local BA's.");
  t.integer("ORBextractor.nFeatures", field(&T::orb, &OrbOptions::n_features), R::closed(50, 20000), "keypoints",
            "ORB features per frame over all pyramid levels. Raise it for low-texture seabeds.");
  t.real("ORBextractor.scaleFactor", field(&T::orb, &OrbOptions::scale_factor), R::open(1, 2), "-",
         "Scale step between pyramid levels.");
  t.integer("ORBextractor.nLevels", field(&T::orb, &OrbOptions::n_levels), R::closed(1, 16), "-",
            "Number of pyramid levels.");
  t.integer("ORBextractor.iniThFAST", field(&T::orb, &OrbOptions::ini_th_fast), R::closed(1, 255), "intensity",
            "The FAST threshold tried first.");
  t.integer("ORBextractor.minThFAST", field(&T::orb, &OrbOptions::min_th_fast), R::closed(1, 255), "intensity",
            "The FAST threshold in cells where iniThFAST finds no corner. Lower it for murky, low-contrast "
            "images.")
      .rule("in [1, iniThFAST]");
  t.integer("ORBextractor.cell_px", field(&T::orb, &OrbOptions::cell_px), R::closed(8, 256), "px",
            "Side of the grid cells that spread keypoints over each level.");
  t.real("ThDepth", &T::th_depth, R::closed(1e-3, 1e6), "baselines",
         "Points closer than ThDepth x bf / fx metres count as close (reliable depth); they drive keyframe "
         "insertion and culling.");
  t.real("Camera.bf", &T::bf, R::closed(1e-3, 1e6), "px m",
         "fx times the virtual stereo baseline, used in the stereo reprojection residual and in ThDepth.");
  t.integer("Tracking.depth_edge_px", &T::depth_edge_px, R::closed(0, 32), "px",
            "A keypoint whose depth image holds, within this radius, a depth more than 10 % nearer or farther "
            "than its own is on an occlusion edge: it gets no depth, so it is matched as a monocular keypoint "
            "and makes no map point from its frame. Its depth may be either surface's, a corner made by two "
            "surfaces moves with the viewpoint, and in water the restoration's gain jumps across the edge. Cover "
            "the depth camera's registration error; 0 = off.");
  t.real("Tracking.depth_align_sigma_m", &T::depth_align_sigma_m, R::closed(0, 10), "m",
         "Aligns each frame's depth to the last tracked frame's surface in the same pose optimisation as the ORB "
         "matches: point-to-plane pairs by projective association, each with this standard deviation at 1 m "
         "(growing with the square of the depth). The surface does not depend on the colour image, so it holds "
         "the pose where water or blur leave few ORB inliers. Smaller trusts the depth more; 0 = off.");
  t.integer("Tracking.depth_align_below_inliers", &T::depth_align_below_inliers, R::closed(0, 100000), "inliers",
            "The depth alignment runs on frames whose ORB-only pose has fewer inliers than this: where the "
            "matches fix the pose, the depth's own errors (registration, timing) would only bias it.");
  t.integer("Tracking.min_init_features", &T::min_init_features, R::closed(10, 100000), "keypoints",
            "Keypoints with valid depth that a frame needs to start the map.");
  t.integer("Tracking.min_inliers", &T::min_inliers, R::closed(6, 10000), "matches",
            "Map inliers a frame needs to count as tracked. ORB-SLAM2 asks for 30; RGB-D inliers nearly all "
            "carry depth (three residuals each), and 20 loses fewer frames in murky water.");
  t.integer("Tracking.min_inliers_after_reloc", &T::min_inliers_after_reloc, R::closed(6, 10000), "matches",
            "Inliers needed to accept a relocalisation, and to count as tracked for max_keyframe_gap frames "
            "after it.")
      .rule("in [min_inliers, 10000]");
  t.integer("Tracking.max_keyframe_gap", &T::max_keyframe_gap, R::closed(1, 100000), "frames",
            "A keyframe is due after this many frames (ORB-SLAM uses fps). None is inserted this soon after a "
            "relocalisation.");
  t.integer("Tracking.min_keyframe_gap", &T::min_keyframe_gap, R::closed(0, 100000), "frames",
            "Earliest frame after the last keyframe at which a new one may be made while local mapping is idle.")
      .rule("in [0, max_keyframe_gap]");
  t.real("Tracking.kf_ref_ratio", &T::kf_ref_ratio, R::closed(0.1, 1), "-",
         "A new keyframe is made when inliers drop below ratio x the reference keyframe's tracked points (0.4 "
         "while the map has fewer than 2 keyframes). Higher gives more keyframes.");
  t.real("Tracking.revisit_keyframe_distance_m", &T::revisit_keyframe_distance_m, R::at_least(0), "m",
         "Revisits: no new keyframe is made where a keyframe of the local map taken at least revisit_after_s "
         "earlier lies within this distance and revisit_keyframe_angle_deg, unless tracking is weak; the old "
         "keyframe's points are tracked instead. Bounds the map on surveys that fly over mapped ground. 0 = off "
         "(ORB-SLAM2's rule alone).");
  t.real("Tracking.revisit_keyframe_angle_deg", &T::revisit_keyframe_angle_deg, R::closed(0, 180), "deg",
         "The largest angle between the optical axes of the frame and of the older keyframe, for the revisit rule.");
  t.real("Tracking.revisit_after_s", &T::revisit_after_s, R::at_least(0), "s",
         "How long before a keyframe must have been taken for the revisit rule to count it: the path just flown is "
         "not a revisit (the tracker needs its dense keyframes through fast motion).");
  t.integer("Tracking.recently_lost_frames", &T::recently_lost_frames, R::closed(0, 1000000), "frames",
            "Frames spent in RECENTLY_LOST before the state becomes LOST.");
  t.integer("Tracking.reloc_candidates", &T::reloc_candidates, R::closed(1, 1000), "keyframes",
            "Keyframes from the place index tried for each relocalisation.");
  t.integer("Tracking.reinit_after_lost_frames", &T::reinit_after_lost_frames, R::closed(0, 1000000), "frames",
            "After this many consecutive frames that neither tracked nor relocalised, the next frame with at "
            "least min_init_features depth keypoints starts a new map segment at the last tracked pose "
            "(segments are not aligned to each other). 0 = never.");
  t.real("Tracking.search_th_last", &T::search_th_last, R::closed(0.5, 100), "px (level 0)",
         "Search window when matching against the last frame; doubled on a retry.");
  t.real("Tracking.search_th_local", &T::search_th_local, R::closed(0.5, 100), "factor",
         "Search-window factor for local map points (5 right after a relocalisation).");
  t.integer("Tracking.triangulation_neighbours", field(&T::local_mapping, &LocalMappingOptions::triangulation_neighbours),
            R::closed(0, 50), "keyframes",
            "Covisible keyframes used to triangulate new points; 0 turns triangulation off.");
  t.integer("Tracking.fusion_neighbours", field(&T::local_mapping, &LocalMappingOptions::fusion_neighbours),
            R::closed(0, 50), "keyframes", "Covisible keyframes searched for duplicate points to fuse; 0 = off.");
  t.integer("Tracking.ba_max_local_keyframes",
            field(&T::local_mapping, &LocalMappingOptions::ba, &LocalBaOptions::max_local_keyframes),
            R::closed(1, 100), "keyframes", "Free keyframes in local BA: the new keyframe and its best covisibles.")
      .deprecated("Tracking.ba_keyframes");
  t.integer("Tracking.ba_max_fixed_keyframes",
            field(&T::local_mapping, &LocalMappingOptions::ba, &LocalBaOptions::max_fixed_keyframes),
            R::closed(0, 100), "keyframes", "Fixed keyframes that constrain the local points in BA.")
      .deprecated("Tracking.ba_fixed_keyframes");
  t.integer("Tracking.ba_iterations_robust",
            field(&T::local_mapping, &LocalMappingOptions::ba, &LocalBaOptions::iterations_robust),
            R::closed(0, 100), "iterations", "Local BA iterations with the Huber loss, before outliers are removed.");
  t.integer("Tracking.ba_iterations_refine",
            field(&T::local_mapping, &LocalMappingOptions::ba, &LocalBaOptions::iterations_refine),
            R::closed(0, 100), "iterations",
            "Local BA iterations after outliers are removed, in the same Ceres solve as the robust ones.");
  t.real("Tracking.ba_refine_tolerance",
         field(&T::local_mapping, &LocalMappingOptions::ba, &LocalBaOptions::refine_tolerance),
         R::closed(1e-12, 0.5), "fraction",
         "The refinement stops once an iteration lowers the cost by less than this fraction, and that last "
         "step is undone (as Ceres' function_tolerance).");
  t.real("Tracking.cull_ratio", field(&T::local_mapping, &LocalMappingOptions::cull_ratio), R::left_open(0.5, 1),
         "-", "A keyframe is culled when more than this share of its close points is seen by at least 3 other "
         "keyframes.")
      .deprecated("Tracking.kf_cull_ratio");
  t.flag("Tracking.cull_keyframes", field(&T::local_mapping, &LocalMappingOptions::cull_keyframes),
         "Turns redundant-keyframe culling on or off.");
  t.integer("Tracking.global_ba_iterations", &T::global_ba_iterations, R::closed(0, 1000), "iterations",
            "Iterations of each stage (robust, refined) of the global BA over all keyframes and points at "
            "shutdown; the written trajectory follows its keyframes. 0 = off.");
  t.flag("Tracking.loop_closing", field(&T::loop, &LoopClosingOptions::enabled),
         "Loop closing and map merging (bag-of-words place recognition, verification, pose-graph correction, "
         "global BA). Off: odometry with local BA only, as before.");
  t.choice("Tracking.place_ranking", &T::place_ranking, {"bow", "thumbnail"},
         "How relocalisation ranks keyframes: bow (bag of words, with loop closing on) or thumbnail "
         "(correlation of 40x30 grey thumbnails).");
  t.text("Tracking.vocabulary", &T::vocabulary, "path",
         "The ORB vocabulary file for place recognition (`seamesh vocab train`). Empty: the one that ships "
         "with seamesh.");
  t.integer("Tracking.loop_consistency", field(&T::loop, &LoopClosingOptions::consistency), R::closed(0, 20),
            "keyframes",
            "Consecutive keyframes whose candidate places must agree before a loop is verified. Lower closes "
            "sooner and risks false loops.");
  t.integer("Tracking.loop_min_inliers", field(&T::loop, &LoopClosingOptions::min_inliers), R::closed(20, 1000),
            "matches",
            "Pose inliers the keyframe needs against the matched place for the loop to be accepted. Raise it "
            "over repetitive seabeds.");
  t.integer("Tracking.loop_min_keyframes_between", field(&T::loop, &LoopClosingOptions::min_keyframes_between),
            R::closed(0, 100000), "keyframes",
            "Keyframes a map segment needs before its first loop check, and between two closures.");
  t.integer("Tracking.loop_direct_levels_up", field(&T::loop, &LoopClosingOptions::direct_levels_up),
            R::closed(0, 6), "levels",
            "Level of the vocabulary's direct index above the words that groups features for matching.");
  t.integer("Tracking.loop_pose_graph_iterations", field(&T::loop, &LoopClosingOptions::pose_graph_iterations),
            R::closed(1, 1000), "iterations", "Iterations of the essential-graph optimisation after a closure.");
  t.integer("Tracking.loop_strong_covisibility", field(&T::loop, &LoopClosingOptions::strong_covisibility),
            R::closed(15, 100000), "points",
            "Shared points that make a covisibility edge of the essential graph (besides the spanning tree and "
            "loop edges).");
  t.real("Tracking.loop_max_drift", field(&T::loop, &LoopClosingOptions::max_drift), R::closed(0, 1), "fraction",
         "A loop is refused when its correction exceeds this share of the path flown since the matched "
         "keyframe (plus loop_max_drift_floor_m): odometry drifts a few percent at most, and over repeated "
         "structure a verified match can be a copy of the place metres away. Raise it for odometry known to "
         "drift more; 0: off.");
  t.real("Tracking.loop_max_drift_floor_m", field(&T::loop, &LoopClosingOptions::max_drift_floor_m),
         R::closed(0, 100), "m", "The correction always allowed, whatever the path (see loop_max_drift).");
  t.flag("Tracking.loop_global_ba", field(&T::loop, &LoopClosingOptions::global_ba),
         "Run a global BA over the corrected map segment after each closure (in its own thread in real-time "
         "mode).");
  t.integer("Tracking.loop_global_ba_iterations", field(&T::loop, &LoopClosingOptions::global_ba_iterations),
            R::closed(1, 1000), "iterations", "Iterations of each stage of the global BA after a closure.");
  t.flag("Tracking.rolling_shutter_refine", &T::rolling_shutter_refine,
         "With a rolling shutter (Camera.rolling_shutter_line_s): once a frame is tracked, re-correct its "
         "keypoints with the rotation rate its own pose measures and refine the pose again.");
  t.flag("Tracking.depth_time_correction", &T::depth_time_correction,
         "Read keypoint depth where the keypoint lands at the depth image's own stamp, predicted by the "
         "motion model. Off: no gain measured on TUM (docs/results.md).");
  t.cross_check([](const T& o) {
    if (o.orb.min_th_fast > o.orb.ini_th_fast)
      throw SettingsError("key 'ORBextractor.minThFAST' must be at most ORBextractor.iniThFAST");
    if (o.min_inliers_after_reloc < o.min_inliers)
      throw SettingsError("key 'Tracking.min_inliers_after_reloc' must be at least Tracking.min_inliers");
    if (o.min_keyframe_gap > o.max_keyframe_gap)
      throw SettingsError("key 'Tracking.min_keyframe_gap' must be at most Tracking.max_keyframe_gap");
    if (!(o.fps >= 0)) throw SettingsError("key 'Camera.fps' must be at least 0");
    if (!(std::abs(o.rolling_shutter_line_s) <= 1e-3))
      throw SettingsError("key 'Camera.rolling_shutter_line_s' must be in [-0.001, 0.001]");
  });
  return t;
}

}  // namespace

const OptionTable<TrackingOptions>& tracking_option_table() {
  static const OptionTable<TrackingOptions> table = make_table();
  return table;
}

void TrackingOptions::check() const { tracking_option_table().check(*this); }

TrackingOptions read_tracking_options(const Settings& s) {
  TrackingOptions o = tracking_option_table().read(s);
  const CameraTiming timing = read_camera_timing(s);
  o.fps = timing.fps;
  o.rolling_shutter_line_s = timing.rolling_shutter_line_s;
  return o;
}

bool has_camera_bf(const Settings& s) { return s.has("Camera.bf"); }

void set_camera_bf(Settings* s, double bf) { s->set("Camera.bf", fmt::format("{:.9g}", bf)); }

namespace tracking {

// The components check their part through the one declaration.
void OrbOptions::check() const {
  TrackingOptions o;
  o.orb = *this;
  o.check();
}

void LocalMappingOptions::check() const {
  TrackingOptions o;
  o.local_mapping = *this;
  o.check();
}

void LoopClosingOptions::check() const {
  TrackingOptions o;
  o.loop = *this;
  o.check();
}

}  // namespace tracking
}  // namespace seamesh
