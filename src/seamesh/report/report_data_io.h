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
//   settings.yaml            shown verbatim
//   previews/*.png           embedded, in name order
#include <string>

#include "seamesh/report/report.h"

namespace seamesh {

// Throws IoError when `dir` is not a folder or a present file is malformed.
ReportData read_report_data(const std::string& dir);

// Timings from a timings.csv; throws IoError "file:line: ..." on a bad header or row.
std::vector<FrameTiming> read_timings_csv(const std::string& path);

// Feature counts from a features.csv (see above); throws IoError on a bad header or row.
FeatureCounts read_features_csv(const std::string& path);

}  // namespace seamesh
