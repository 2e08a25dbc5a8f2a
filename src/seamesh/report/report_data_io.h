#pragma once
// Builds a ReportData from a `seamesh run` output folder, so report.html can
// be (re)made from the files alone, e.g. after an interrupted run.
//
// Files read (all optional unless noted; a file that exists but is malformed
// is an error naming the file and line):
//   timings.csv              header frame,stamp,enhance_ms,track_ms,map_ms[,total_ms,...,drop]; rows
//                            whose drop is forced or tracking_behind (not tracked) are left out
//   trajectory.tum           the estimate, T_world_cam
//   groundtruth_aligned.tum  ground truth in the estimate's world frame
//   features.csv             header frame and any of gftt_raw,gftt_enhanced,orb_raw,orb_enhanced
//   summary.json             "dataset" (string); "ate" {rmse,mean,median,std,min,max,matched} or null;
//                            "map_size" {mesh_vertices,mesh_triangles,mesh_bytes,point_cloud_points,
//                            point_cloud_bytes,voxels_1cm,voxel_bytes} (mesh entries may also come
//                            from "mesh" {vertices,triangles} and the size of mesh.ply); other top-level numbers,
//                            strings and booleans become the facts at the top of the report
//   summary.json             "rpe" {delta_1_frame, delta_1_s}: each null or {trans_m {rmse,mean,median,max},
//                            rot_deg {...}, pairs}
//   summary.json             "loop_closing" {enabled, loops, merges, closures: [{kind, frame, stamp,
//                            keyframe, matched_keyframe, matched_frame, inliers, correction_m,
//                            correction_deg, time_ms, global_ba_ms, query_position [x,y,z],
//                            match_position [x,y,z]}]} (absent in runs before loop closing)
//   trajectory_online.tum    every frame's pose as tracked, before later corrections
//   settings.yaml            shown verbatim
//   previews/*.png           embedded, in name order, captioned by summary.json's "previews" [{file, caption}]
#include <optional>
#include <string>

#include "seamesh/report/report.h"

namespace seamesh {

// Throws IoError when `dir` is not a folder or a present file is malformed.
ReportData read_report_data(const std::string& dir);

// The loop-closing outputs of run folder `dir`: summary.json's "loop_closing"
// and trajectory_online.tum. nullopt when neither exists (a run before loop
// closing); with only the trajectory, enabled is true and there are no
// closures. Throws IoError naming the file (and the closure's index) when
// "loop_closing" is malformed: not an object, a closure whose kind is not
// "loop" or "merge", a position that is not three numbers.
std::optional<LoopClosingData> read_loop_closing(const std::string& dir);

// Timings from a timings.csv; throws IoError "file:line: ..." on a bad header or row.
std::vector<FrameTiming> read_timings_csv(const std::string& path);

// Feature counts from a features.csv (see above); throws IoError on a bad header or row.
FeatureCounts read_features_csv(const std::string& path);

}  // namespace seamesh
