#pragma once
// Descriptor matching guided by geometry (ORB-SLAM's ORBmatcher, re-derived):
// projection search windows scaled by pyramid level, Hamming thresholds, a
// ratio test and a rotation-consistency histogram.
#include <Eigen/Core>
#include <vector>

#include "seamesh/tracking/frame.h"
#include "seamesh/tracking/map.h"

namespace seamesh::tracking {

constexpr int kHammingHigh = 100;  // loose match threshold (projection search)
constexpr int kHammingLow = 50;    // strict threshold (unguided / fusion)

// Projects the points matched in `last` (with last.T_cam_world) into `cur`
// (with its predicted cur.T_cam_world) and matches within th * scale(level)
// pixels. Fills cur.points; returns the number of new matches.
int search_from_last_frame(Frame& cur, const Frame& last, double th);

// Projects local map points (not yet matched in cur) into cur and matches in a
// window th * (2.5 or 4 by viewing angle) * scale(predicted level), with a
// 0.8 ratio test. Increments n_visible of points in the frustum (unless
// count_visible is false: a search that is not a tracked frame, such as loop
// verification, must not lower the points' found ratio). Returns the number
// of new matches.
int search_local_points(Frame& cur, const std::vector<MapPointPtr>& points, double th, bool count_visible = true);

// Unguided matching of kf's map-pointed keypoints against every keypoint of
// cur (ratio 0.7, Hamming <= kHammingLow, rotation check). Fills cur.points
// where empty. Returns the number of matches.
int search_keyframe(const KeyFrame& kf, Frame& cur);

// Projects points into kf and fuses duplicates: a point whose best keypoint
// already has a point replaces (or is replaced by) the one with fewer
// observations; otherwise it gains an observation. Returns fusions made.
int fuse_points(Map& map, KeyFrame* kf, const std::vector<MapPointPtr>& points, double th);

// Pairs (i1, i2) of keypoints without map points in kf1 and kf2 whose
// descriptors match (ratio 0.6, <= kHammingLow) and that satisfy the epipolar
// constraint within 3.84 sigma^2.
std::vector<std::pair<int, int>> search_for_triangulation(const KeyFrame& kf1, const KeyFrame& kf2);

}  // namespace seamesh::tracking
