#pragma once
// report.html: one self-contained, offline-readable page with the figures and
// tables a reader of the paper expects, as inline SVG made by svg_chart.h.
// The page fits the run: a chart whose series are all empty, or identical
// (features with and without enhancement when nothing was enhanced), is left
// out, and ground truth is shown over the run's span only.
//
// Sections (each an element with this id; a section whose data is missing
// says so instead of drawing, unless noted):
//   #timing      per-frame processing time stacked by stage      (paper Fig. 9)
//   #trajectory  top view, x/y/z and roll/pitch/yaw over time    (paper Fig. 12)
//   #features    feature counts with and without enhancement     (paper Fig. 7);
//                left out when the two are identical (no enhancement)
//   #map-size    mesh vs point cloud vs 1 cm voxels              (paper Table II)
//   #ate         ATE mean / median / RMSE per run                (paper Table III),
//                the error over time and the top view coloured by it (as evo_ape --plot)
//   #rpe         relative pose error per delta (only with ReportData::rpe)
//   #loop-closure  online vs corrected trajectory, loop edges and the closures
//                (only when the run recorded loop closing, see LoopClosingData)
//   #previews    preview renders of the mesh (PNG, base64-embedded)
//   #settings    the effective settings
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "seamesh/core/pose.h"
#include "seamesh/report/svg_chart.h"

namespace seamesh {

// One row of timings.csv. Milliseconds of wall time per stage.
struct FrameTiming {
  int frame = 0;
  double stamp_s = 0.0;
  double enhance_ms = 0.0;
  double track_ms = 0.0;
  double map_ms = 0.0;
  double rss_mb = 0.0;  // resident set after the frame; 0 = not recorded
};

// Features detected per frame on the raw and on the enhanced image. Each
// series is optional (empty); a non-empty one has one value per `frame`.
struct FeatureCounts {
  std::vector<int> frame;
  std::vector<double> gftt_raw, gftt_enhanced;
  std::vector<double> orb_raw, orb_enhanced;
  bool empty() const { return gftt_raw.empty() && gftt_enhanced.empty() && orb_raw.empty() && orb_enhanced.empty(); }
};

// Size of the map in three representations (paper Table II). Unknown
// entries stay empty and print as "n/a".
struct MapSizeTable {
  std::optional<uint64_t> mesh_vertices, mesh_triangles, mesh_bytes;
  std::optional<uint64_t> point_cloud_points, point_cloud_bytes;
  std::optional<uint64_t> voxels_1cm, voxel_bytes;
  bool voxels_estimated = false;  // counted by a sketch (eval/map_size.h), not exactly
};

// One row of the ATE table, metres (e.g. "without enhancement").
struct AteRow {
  std::string name;
  double mean_m = 0, median_m = 0, rmse_m = 0, std_m = 0, min_m = 0, max_m = 0;
  size_t matched = 0;  // associated poses
};

// One row of the RPE table (evo_rpe's rules, eval/ate.h compute_rpe):
// translation in metres and rotation angle in degrees of the relative error
// over pose pairs `delta` apart.
struct RpeRow {
  std::string delta;  // e.g. "1 frame", "1 s"
  double trans_rmse_m = 0, trans_mean_m = 0, trans_median_m = 0, trans_max_m = 0;
  double rot_rmse_deg = 0, rot_mean_deg = 0, rot_median_deg = 0, rot_max_deg = 0;
  size_t pairs = 0;
};

// One loop closure or map merge of summary.json's "loop_closing.closures".
// NaN / -1: not recorded.
struct LoopClosureRow {
  std::string kind;  // "loop" or "merge"
  int frame = -1;    // the frame at which the closure was applied
  double stamp_s = std::numeric_limits<double>::quiet_NaN();
  int keyframe = -1, matched_keyframe = -1, matched_frame = -1;
  int inliers = -1;
  double correction_m = std::numeric_limits<double>::quiet_NaN();
  double correction_deg = std::numeric_limits<double>::quiet_NaN();
  double time_ms = std::numeric_limits<double>::quiet_NaN();
  double global_ba_ms = std::numeric_limits<double>::quiet_NaN();
  // Camera centres of the query and matched keyframes in the final world frame, metres.
  std::optional<Eigen::Vector3d> query_position, match_position;
};

// What a run recorded of loop closing: summary.json's "loop_closing" and
// trajectory_online.tum (every frame's pose as tracked, before later bundle
// adjustments and loop corrections).
struct LoopClosingData {
  bool enabled = false;  // Tracking.loop_closing of the run
  int loops = 0, merges = 0;
  std::vector<LoopClosureRow> closures;
  Trajectory online;  // empty: not recorded
};

struct ReportData {
  std::string title = "seamesh report";
  std::string dataset;        // path or name of the input sequence
  std::string settings_text;  // the effective settings (settings.yaml), shown verbatim
  // Facts shown at the top, in order, e.g. {"frames", "150"}, {"keyframes", "23"}.
  std::vector<std::pair<std::string, std::string>> summary;

  std::vector<FrameTiming> timings;
  // Estimated T_world_cam, and ground truth already aligned into the same
  // world frame (x right, y down, z forward of the first camera). Empty
  // ground_truth: no ground truth.
  Trajectory estimate;
  Trajectory ground_truth;
  FeatureCounts features;
  std::optional<MapSizeTable> map_size;
  std::vector<AteRow> ate;
  std::vector<RpeRow> rpe;  // empty: no #rpe section
  // nullopt: the run recorded nothing of loop closing (older runs); no #loop-closure section then.
  std::optional<LoopClosingData> loop_closing;
  std::vector<std::string> preview_pngs;  // paths of PNG files, embedded as base64
  // Caption per preview, in the order of preview_pngs; missing or empty: the file name.
  std::vector<std::string> preview_captions;
};

// Whether a chart of `series` shows anything: false when no series has a
// finite point, or when there are two or more series and all are identical
// (same x and y), which compares nothing.
bool chart_worth_drawing(const std::vector<ChartSeries>& series);

// The ground truth over the run's span: the poses of data.ground_truth within
// `max_dt_s` (evo's matching tolerance) of the stamps of the processed frames
// (data.timings), or of the estimate when no timings were recorded.
Trajectory ground_truth_of_run(const ReportData& data, double max_dt_s = 0.01);

// Translational error of each estimated pose matched to the ground truth
// after SE(3) alignment (evo_ape -a, as the run's ATE), in time order.
// nullopt when fewer than 3 poses match in time.
struct PoseErrors {
  std::vector<double> t_s;                  // stamp minus the first estimated stamp
  std::vector<Eigen::Vector3d> position;    // the aligned estimate, in the ground truth's frame, metres
  std::vector<double> error_m;
};
std::optional<PoseErrors> pose_errors(const Trajectory& estimate, const Trajectory& ground_truth);

// Roll, pitch and yaw in degrees of a camera rotation R_world_cam, for the
// camera axes x right, y down, z forward: R = Ry(yaw) * Rx(pitch) * Rz(roll)
// (yaw about the vertical, pitch about the right axis, roll about the
// optical axis). Pitch is in [-90, 90].
Eigen::Vector3d roll_pitch_yaw_deg(const Eigen::Matrix3d& R_world_cam);

// The page as a string. Throws IoError naming a preview PNG that cannot be
// read or is not a PNG; throws Error when a feature series does not match
// features.frame in length.
std::string render_report_html(const ReportData& data);

// Writes render_report_html(data) to `path` atomically. Throws IoError naming the path.
void write_report_html(const std::string& path, const ReportData& data);

}  // namespace seamesh
