#pragma once
// Pose-only optimisation and local bundle adjustment (Ceres, kept behind this
// header: it exposes Eigen and seamesh types only).
//
// Residuals (hand-written Jacobians, checked numerically in the tests): for a
// keypoint with depth, the "stereo" residual of ORB-SLAM's RGB-D mode,
// r = [u, v, u_right]_projected - [u, v, u_right]_observed with
// u_right = u - bf / z; for one without depth, the first two rows. Each row is
// scaled by 1/sigma of the keypoint's pyramid level. The pose is T_cam_world,
// perturbed on the left: T <- (Exp(phi) R, Exp(phi) t + rho), tangent (rho, phi).
#include <Eigen/Core>
#include <atomic>
#include <functional>
#include <mutex>

#include "seamesh/core/pose.h"
#include "seamesh/tracking/chi2.h"
#include "seamesh/tracking/depth_alignment.h"
#include "seamesh/tracking/frame.h"
#include "seamesh/tracking/map.h"

namespace seamesh::tracking {

struct ProjectionModel {
  double fx, fy, cx, cy, bf;
};

// Residual of one observation. dim is 3 (stereo) or 2 (mono); obs holds
// (u, v, u_right); for dim 2, r[2] is 0. J_pose (dim x 6) is d r / d (rho,
// phi); J_point (dim x 3) is d r / d p_world. Returns false when the point is behind the camera
// (z <= 1e-6); r is then undefined.
bool reprojection_residual(const ProjectionModel& m, const Pose& T_cam_world, const Eigen::Vector3d& p_world,
                           const Eigen::Vector3d& obs, double inv_sigma, int dim, double* r,
                           Eigen::Matrix<double, 3, 6>* J_pose, Eigen::Matrix<double, 3, 3>* J_point);

// The left update of the pose manifold.
Pose pose_plus(const Pose& T_cam_world, const Eigen::Matrix<double, 6, 1>& delta);

// Exp of so(3) (Rodrigues) and, when Jl is not null, the left Jacobian of
// SO(3) at w: Exp(w + d) = Exp(Jl(w) d) Exp(w) to first order in d. The
// bundle adjustments keep each rotation as a rotation vector w about its
// starting value R0, R = Exp(w) R0, so the Jacobian of a residual in w is its
// left-perturbation Jacobian (J_rot of ba_residual) times Jl(w).
void so3_exp(const Eigen::Vector3d& w, Eigen::Matrix3d& R, Eigen::Matrix3d* Jl);

// The same residual in the parametrisation of the bundle adjustments: the
// pose T_cam_world as two blocks, t (Euclidean, t <- t + dt) and R (left
// update R <- Exp(phi) R). Always three rows: for dim 2 (no depth) r[2] and
// the third Jacobian rows are 0, which leaves the cost and any loss of the
// squared norm unchanged. Every residual then has 3 rows and every parameter
// block a 3-dimensional tangent, so Ceres' Schur eliminator runs its
// fixed-size <3, 3, 3> specialisation instead of the dynamic-size one that a
// mix of 2- and 3-row residuals on 6-dimensional poses needs (faster, and
// the same minimum). J_t, J_rot, J_point (each 3x3, may be null) are
// d r / d t, d r / d phi, d r / d p_world.
// Returns false when the point is behind the camera (z <= 1e-6).
bool ba_residual(const ProjectionModel& m, const Eigen::Matrix3d& R_cam_world, const Eigen::Vector3d& t_cam_world,
                 const Eigen::Vector3d& p_world, const Eigen::Vector3d& obs, double inv_sigma, int dim, double* r,
                 Eigen::Matrix3d* J_t, Eigen::Matrix3d* J_rot, Eigen::Matrix3d* J_point);

struct PoseOptimizationOptions {
  int rounds = 4;
  int iterations_per_round = 10;
  double chi2_mono = kChi2Mono95;
  double chi2_stereo = kChi2Stereo95;
  // With a surface (not null): point-to-plane residuals of the frame's depth
  // against it join the reprojections, paired again at the start of each
  // round. They keep their Huber loss in every round and take no part in the
  // outlier classification.
  const DepthConstraint* depth = nullptr;
};

// Optimises frame.T_cam_world over its matched points (positions fixed) with
// a Huber loss, re-classifying outliers by chi2 after each round (ORB-SLAM2's
// four rounds, the loss dropped in the last). Sets frame.outlier; returns the
// inliers. With fewer than 3 matches the pose is left as it is and 0 returned.
// The pose is solved for as an update [rho, w] of the starting pose,
// T = (Exp(w), rho) T0 (no Ceres manifold), and returned re-orthonormalised.
// depth_pairs (may be null) receives the depth pairs of the last round.
int optimize_pose(Frame& frame, const PoseOptimizationOptions& options = {}, int* depth_pairs = nullptr);

struct LocalBaOptions {
  // The new keyframe and its best covisibles. A smaller window is cheaper
  // and about as accurate, but less robust to a hard stretch (motion blur):
  // it loses frames there that a window of 10 keeps.
  int max_local_keyframes = 10;
  int max_fixed_keyframes = 10;  // fixed keyframes (most shared points first) that constrain the local points
  int iterations_robust = 4;     // with Huber, before outlier removal
  // Iterations without the outliers. One: with the tolerance below the
  // refinement nearly always takes one step and then computes a second only
  // to discard it (its decrease under the tolerance). Capping it at one
  // step skips that linear solve and cost evaluation; the trajectories are
  // the same.
  int iterations_refine = 1;
  // The refinement stops once an iteration lowers the cost by less than this
  // fraction (Ceres' function_tolerance; its default is 1e-6). It starts at
  // the robust stage's solution, so one iteration usually does it. 1e-3
  // saves iterations without changing the clean trajectories and helps the
  // degraded ones; a looser 1e-2 stops too early on degraded runs.
  double refine_tolerance = 1e-3;
  // Both stages run Ceres' Levenberg-Marquardt with the dense Schur solver
  // (points eliminated) and without Jacobi scaling (LM damps with diag(J^T J),
  // so its steps do not depend on a column scaling, and the scaling is pure
  // cost). Poses are a translation block and a rotation vector about the
  // keyframe's starting rotation (see so3_exp), which is cheaper than a
  // quaternion manifold and gives the same trajectory.
  // Each Ceres solve has a fixed cost (preprocessing, Schur structure, first
  // evaluation) that is large against a one-iteration refinement, so both
  // stages run in one Ceres solve (optimizer.cc, BaSchedule): at the
  // Jacobian evaluation that starts the refinement the Huber loss is removed
  // and the costs classify themselves, and the refinement's tolerance is
  // applied by undoing a step that lowers the cost by less than it.
  // The one difference from two solves is Levenberg-Marquardt's trust
  // region, which carries over into the refinement step instead of starting
  // again at 1e4; the step it gives differs from two solves' only slightly,
  // and the trajectories only as far as such small changes move them.
  // Cheaper schedules (no refinement, fewer robust iterations, a robust-stage
  // tolerance, fewer fixed keyframes) lose frames on degraded runs or move
  // their ATE; the measurements behind these defaults, and where the time
  // of local BA goes, are in docs/results.md. Fixed keyframes enter as data
  // (a point-only residual block), which is cheaper than constant pose blocks.
};
struct LocalBaStats {
  int local_keyframes = 0, fixed_keyframes = 0, points = 0, observations = 0, outliers_removed = 0;
  int iterations = 0;  // Ceres iterations over both stages (one solve, or two where the robust stage converged)
  double solve_ms = 0;
  // Of solve_ms, as Ceres reports them: problem set-up (preprocessor),
  // residual + Jacobian evaluation, linear solver (Schur elimination and the
  // reduced camera system).
  double setup_ms = 0, evaluate_ms = 0, linear_ms = 0;
};

// Local bundle adjustment around `kf`: its covisible keyframes and their
// points are free, keyframes that see those points but are not covisible
// enough are fixed (and the origin of each map segment, always). Locks
// map.mutex to read and to write back, not while solving; `abort` (may be
// null) stops the solver early when the tracker has a new keyframe waiting.
// Observations left with a chi2 above the 95% bound are erased afterwards.
LocalBaStats local_bundle_adjustment(KeyFrame* kf, Map& map, const LocalBaOptions& options,
                                     const std::atomic<bool>* abort = nullptr);

struct GlobalBaOptions {
  int iterations_robust = 10;  // with Huber, before outlier classification
  int iterations_refine = 10;  // without the loss and the outliers
  double refine_tolerance = 1e-6;  // as LocalBaOptions::refine_tolerance (Ceres' default: run once, at shutdown)
  // Only the keyframes of this map segment and their points (-1: all segments).
  int map_id = -1;
  // Solve on a snapshot with map.mutex released (the loop closer's BA, beside
  // tracking): keyframes and points made meanwhile then follow the keyframe
  // they are attached to (covisibility, or the newest solved keyframe).
  bool unlocked = false;
  // With `unlocked`: called before and after the snapshot is taken and the
  // solution written back (without map.mutex held), to hold other writers
  // (local mapping) meanwhile.
  std::function<void()> pause_writers, resume_writers;
  // With `unlocked`, beside a real-time tracker: the solve (and what follows
  // from it off the lock) runs on a thread of the lowest CPU priority and
  // pauses while the tracker is inside a frame (FrameGate::pass), so that
  // it runs in the tracker's idle time. Null: at the caller's priority, no pauses.
  const FrameGate* yield_to = nullptr;
};
struct GlobalBaStats {
  int keyframes = 0, points = 0, observations = 0, outliers = 0;
  double mean_chi2_after = 0;  // mean chi2 of the inlier observations after the solve
  double solve_ms = 0;
  double longest_lock_ms = 0;  // longest slice of map.mutex held (set-up and write-back work in slices)
  const char* longest_lock_slice = "";  // which one
  double longest_lock_cpu_ms = 0;       // the most CPU time in one slice
};

// Bundle adjustment over every live keyframe and every map point seen by at
// least two of them (ORB-SLAM's global BA, run once when tracking ends). The
// oldest live keyframe of each map segment is fixed (its gauge). Without
// `unlocked` it holds map.mutex throughout, so local mapping must be stopped
// or idle. The set-up reads the map in slices of points and lets a waiting
// tracker in between them (Map::yield); the write-back of poses and points
// is one slice of assignments (normals and distance ranges are computed
// beforehand from the solution, as update_normal_and_depth would). Outlier observations (chi2 above the
// 95% bound after the robust stage) are left out of the refinement but kept
// in the map. Culled keyframes follow their parents. With fewer than two
// keyframes nothing changes.
GlobalBaStats global_bundle_adjustment(Map& map, const GlobalBaOptions& options = {});

// Pose graph (the loop closer's essential graph): nodes are T_cam_world,
// an edge measures T_ci_cj = T_ci_world * T_world_cj. The residual of an
// edge is (translation, 2 x rotation vector part of the quaternion) of
// T_ij_measured^-1 * T_ci_cj, weighted by `weight`. Fixed nodes stay.
struct PoseGraphEdge {
  int i = 0, j = 0;
  Pose T_i_j = Pose::Identity();
  double weight = 1.0;
};
struct PoseGraphStats {
  int nodes = 0, edges = 0, iterations = 0;
  double initial_cost = 0, final_cost = 0, solve_ms = 0;
};
PoseGraphStats optimize_pose_graph(std::vector<Pose>& T_cam_world, const std::vector<char>& fixed,
                                   const std::vector<PoseGraphEdge>& edges, int iterations);

}  // namespace seamesh::tracking
