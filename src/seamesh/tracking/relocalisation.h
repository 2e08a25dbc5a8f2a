#pragma once
// Localising a frame against one keyframe, as relocalisation and loop
// verification both do: descriptor matches with the keyframe's map points,
// PnP RANSAC (EPnP), pose optimisation on the RGB-D residuals, and, when the
// inliers fall short of `target_inliers` (or `always_extend`), more matches
// projected from the keyframe's covisible neighbourhood and a second
// optimisation.
#include <opencv2/core.hpp>

#include "seamesh/tracking/frame.h"
#include "seamesh/tracking/map.h"

namespace seamesh::tracking {

struct LocaliseOptions {
  int min_matches = 15;             // descriptor matches to try the keyframe (ORB-SLAM2's 15)
  int ransac_iterations = 200;      // ours; ORB-SLAM2's PnPsolver runs up to 300
  float ransac_px = 4.0f;           // reprojection threshold, px (ours)
  double ransac_confidence = 0.99;  // ORB-SLAM2's 0.99
  int min_ransac_inliers = 10;      // ORB-SLAM2's 10
  int min_optimised_inliers = 10;   // after the first optimisation (ORB-SLAM2's 10)
  int covisibles = 10;              // neighbours whose points are projected for more matches (ours)
  // Window for those points: search_local_points scales th by 2.5 or 4 by
  // viewing angle, so 10 / 3 is about ORB-SLAM2's 10 px window.
  double search_th = 10.0 / 3.0;
  int target_inliers = 50;
  bool always_extend = false;
  // Count the neighbourhood's points in the frustum as visible (relocalising
  // a frame, which is a view); off for loop verification (search_local_points).
  bool count_visible = true;
  int seed = 0;                     // RANSAC seed (runs repeat)
};

// cur.T_cam_world, cur.points and cur.outlier are overwritten: on success
// they hold the pose (in kf's world frame) and the inlier matches. Returns
// the inliers after the last optimisation (0 when it failed before one).
// The caller holds the map mutex.
int localise_against(Frame& cur, const KeyFrame& kf, const cv::Mat& K, const LocaliseOptions& o);

// Unmatches the keypoints the last pose optimisation flagged as outliers;
// returns the matches left that are map points with observations.
int drop_outliers(Frame& cur);

// A Frame holding kf's features and pose, with no matches (to localise a
// keyframe as a frame).
Frame frame_of_keyframe(const KeyFrame& kf);

}  // namespace seamesh::tracking
