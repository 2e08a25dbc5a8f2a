#pragma once
// The frame's depth against the last tracked frame's surface: a second,
// colour-free constraint in the tracker's pose optimisation.
//
// Water, haze and a dim light take the ORB inliers away from the colour
// image, and the few that are left can agree on a wrong pose. The depth
// sensor's surface is not made by the colour image, so where it is valid it
// still fixes the motion from one frame to the next. The last frame's
// surface (a grid of points and normals, in the world through its pose) is
// paired with the current depth by projective association, as KinectFusion
// does, and each pair is a point-to-plane residual in the same least-squares
// problem as the reprojections (optimizer.h, PoseOptimizationOptions::depth).
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/pose.h"

namespace seamesh::tracking {

// One frame's depth on a grid of nodes every `step` pixels of the raw
// (distorted) image: the point of each node in the camera frame at the
// colour stamp, and its surface normal (facing the camera). A node without
// valid depth has a NaN point; one on a depth edge or next to a hole has a
// NaN normal.
struct DepthGrid {
  int step = 0, cols = 0, rows = 0;
  std::vector<Eigen::Vector3f> point, normal;
  bool empty() const { return point.empty(); }
  // The node nearest to a raw pixel; -1 outside the grid.
  int node_at(const Eigen::Vector2d& px_raw) const;
};

// Builds grids for one camera; the nodes' rays are undistorted once.
class DepthGridBuilder {
 public:
  DepthGridBuilder(const PinholeCamera& camera, int step);
  // depth_m: CV_32F metres, registered to the raw colour image (NaN or
  // <= 5 cm: none). T_depth_color (may be null) maps the colour-stamp camera
  // frame to the depth-stamp one (CaptureMotion::T_depth_color). With a
  // stride above 1 only the nodes a model of that stride takes (set_model)
  // get a normal, and only they and their neighbours a point: a fraction of
  // the work, for the frame that may be the next one's model.
  DepthGrid build(const cv::Mat& depth_m, const Pose* T_depth_color, int stride = 1) const;

 private:
  int step_, cols_, rows_, width_, height_;
  std::vector<Eigen::Vector2f> ray_;  // undistorted normalised coordinates per node
};

// The surface one pose optimisation aligns the frame to: the model (points
// and normals in the world, from the last frame's grid) and the frame's own
// grid that they are projected into.
struct DepthConstraint {
  const PinholeCamera* camera = nullptr;
  const DepthGrid* frame = nullptr;
  std::vector<Eigen::Vector3d> model_world, model_normal_world;
  // Standard deviation of a point-to-plane residual at 1 m depth (metres);
  // it grows with the square of the depth, as structured-light and stereo
  // noise do. Its inverse is the term's weight against the reprojections.
  double sigma_m = 0.02;
  double huber = 2.0;           // in sigmas
  double max_gap_abs_m = 0.05;  // pairs further apart along the ray (+ rel x depth) are not used
  double max_gap_rel = 0.05;
  double min_normal_cos = 0.8;  // model and measured normals agree within ~37 degrees
  int min_pairs = 100;          // fewer: the round runs without the term
};

// The model of a constraint from a grid seen at T_cam_world: every
// `stride`-th node in both directions that has a normal.
void set_model(DepthConstraint& c, const DepthGrid& grid, const Pose& T_cam_world, int stride);

// One pair: the model point in the camera frame of the optimisation's
// starting pose (q), the measured point it was paired with and its normal
// (camera frame), and the residual's inverse sigma.
struct DepthPair {
  Eigen::Vector3d q, y, n;
  double inv_sigma;
};

// Pairs the model with the frame's grid at pose T_cam_world; q is expressed
// in T_start's camera frame.
std::vector<DepthPair> associate(const DepthConstraint& c, const Pose& T_cam_world, const Pose& T_start);

}  // namespace seamesh::tracking
