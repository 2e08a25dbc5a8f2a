#pragma once
// Frame-to-model pose refinement for mapping with external poses.
//
// A pose from elsewhere (a DVL/INS, a motion-capture system, another SLAM
// system) disagrees with the map by its own error: a few centimetres of
// drift or a timing offset put a frame's surface beside the surface that
// earlier frames built, so the mesh gets a second layer and the textures of
// the two frames do not line up. As KinectFusion and voxblox's ICP do, the
// mapper can correct the pose against its own model before it lifts the
// frame: the model is the set of window vertices with their surface normals,
// the data the frame's depth image.
//
// Point-to-plane ICP with projective association: a model point p (world)
// seen by the candidate pose at p_c = T_cam_world p, projected into the raw
// depth image, meets the measured surface on its own ray at
// X = (d / p_c.z) p_c (d: the measured depth there, bilinear); the
// residual is n_c . (p_c - X) with n_c the model normal in the camera. Pairs
// further apart along the ray than max_gap_abs_m + max_gap_rel * d (another
// surface, an occlusion), at a depth edge, or whose model normal disagrees
// with the measured one (a hidden point meeting another surface) are not
// used, and the rest are
// Huber-weighted. Gauss-Newton on a left perturbation exp(xi) T_cam_world,
// with a prior that holds the pose to the predicted one (sigma_t_m,
// sigma_r_rad): a plane alone fixes only three of the six degrees of
// freedom, and the prior keeps the other three where the external pose put
// them.
//
// With a grey image of the frame (CV_8U, registered to the depth), every
// pair also compares the model's grey value with the image's at the
// projection, times the frame's exposure gain (the median ratio over the
// pairs): r = I(u) - gain c, in units of photometric_sigma. The image's
// texture fixes the directions the geometry leaves free (a shift along a
// plane), and the colours' agreement is what a textured mesh needs.
//
// The refinement is refused (the predicted pose kept) when fewer than
// min_points pairs remain or the correction exceeds max_step_m /
// max_step_rad, so a frame the model cannot explain is not dragged onto it.
#include <Eigen/Core>
#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/pose.h"

namespace seamesh {

struct ModelPoint {
  Eigen::Vector3d p_world;
  Eigen::Vector3d n_world;  // unit surface normal
  float intensity = NAN;    // grey value (0-255) the model shows there; NaN: no photometric residual
};

struct PoseRefineOptions {
  int iterations = 6;
  double max_gap_abs_m = 0.05;   // association gate along the ray
  double max_gap_rel = 0.03;
  double huber_m = 0.01;         // Huber threshold of the point-to-plane residual
  double sigma_t_m = 0.02;       // prior on the correction of the predicted pose
  double sigma_r_rad = 0.0175;
  int min_points = 60;
  double max_step_m = 0.10;      // larger corrections are refused
  double max_step_rad = 0.0873;
  double depth_edge_m = 0.03;    // a pair whose 4x4 depth spread exceeds this (+ 3 % of d) is not used
  double min_normal_cos = 0.8;   // the model and measured normals agree within ~37 degrees
  // Photometric residual scale, grey levels (Huber threshold); 0 = geometry only.
  double photometric_sigma = 3.0;
};

struct PoseRefineResult {
  Pose T_world_cam = Pose::Identity();  // refined, or the prediction when not applied
  bool applied = false;
  int points = 0;             // pairs used in the last iteration
  double rms_before_m = 0.0;  // point-to-plane RMS of the used pairs, first and last iteration
  double rms_after_m = 0.0;
  double correction_m = 0.0;  // translation and rotation between prediction and result
  double correction_rad = 0.0;
};

// depth_m: CV_32F metres (NaN or <= 0 invalid), registered to the raw image
// of `camera`. Throws seamesh::Error when depth_m is not CV_32F of the
// camera's size.
PoseRefineResult refine_pose_to_model(const std::vector<ModelPoint>& model, const cv::Mat& depth_m,
                                      const PinholeCamera& camera, const Pose& T_world_cam_predicted,
                                      const PoseRefineOptions& options = {}, const cv::Mat& gray = {});

}  // namespace seamesh
