#pragma once
// Trajectory evaluation with the rules of evo (evo_ape / evo_rpe), so that
// seamesh's figures can be compared with published ones.
#include <optional>
#include <string>
#include <vector>

#include "seamesh/core/pose.h"

namespace seamesh {

enum class Alignment { kNone, kSe3, kSim3 };
// "none", "se3", "sim3". Throws Error otherwise.
Alignment parse_alignment(const std::string& name);

// Pairs of indices (estimate, reference) matched by time, as evo's
// sync.associate_trajectories: walks the trajectory with fewer poses and
// takes, for each of its stamps, the nearest stamp of the other within
// max_dt_s (not one-to-one). Input need not be sorted.
std::vector<std::pair<size_t, size_t>> associate_by_time(const Trajectory& est, const Trajectory& ref,
                                                         double max_dt_s);

// Umeyama (1991) least-squares similarity with dst ~ s R src + t. With
// with_scale false, s = 1. Returns nullopt for fewer than 3 points or a
// degenerate configuration. R is always a rotation (det +1), never a reflection.
struct Similarity {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double s = 1.0;
};
std::optional<Similarity> umeyama(const std::vector<Eigen::Vector3d>& src,
                                  const std::vector<Eigen::Vector3d>& dst, bool with_scale);

struct ErrorStats {
  double rmse = 0, mean = 0, median = 0, std = 0, min = 0, max = 0, sse = 0;
  size_t count = 0;
};
ErrorStats compute_stats(std::vector<double> errors);

struct AteResult {
  ErrorStats stats;        // translation error, metres
  size_t matched = 0;      // number of associated poses
  Similarity alignment;    // applied to the estimate
  std::vector<double> errors;  // per matched pose, in association order
  std::vector<std::pair<size_t, size_t>> pairs;
};

struct AteOptions {
  Alignment align = Alignment::kSe3;
  double max_dt_s = 0.01;
  bool match_by_index = false;  // KITTI files have no stamps
};

// Absolute trajectory error (translation part), evo_ape -r trans_part.
// Throws Error when fewer than 3 poses match ("no overlap in time").
AteResult compute_ate(const Trajectory& est, const Trajectory& ref, const AteOptions& options);

struct RpeOptions {
  // Delta between the poses of each pair: in frames (unit "frames") or in
  // metres of travelled path (unit "m"), as evo_rpe --delta / --delta_unit;
  // or in seconds (unit "s"), as the TUM benchmark's evaluate_rpe.py: each
  // pose paired with the one nearest delta seconds later, kept when within
  // 5 % of delta of it.
  double delta = 1.0;
  std::string delta_unit = "frames";
  double max_dt_s = 0.01;
  bool match_by_index = false;
  // evo_rpe --all_pairs: every pair of poses delta apart, not a sliding start.
  bool all_pairs = false;
};
struct RpeResult {
  ErrorStats trans_m;    // translation part of the relative error, metres
  ErrorStats rot_deg;    // rotation angle of the relative error, degrees
  size_t pairs = 0;
};
// Relative pose error E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j) over the associated poses.
RpeResult compute_rpe(const Trajectory& est, const Trajectory& ref, const RpeOptions& options);

// The poses of `ref` whose stamps lie within max_dt_s of the span of
// `stamps` (the first to the last), in their order: the ground truth of a
// run over part of a sequence. Empty stamps give an empty trajectory.
Trajectory crop_to_span(const Trajectory& ref, const std::vector<double>& stamps, double max_dt_s);

// Rigid alignment est ~ S * ref from whole poses of matched pairs (indices
// into est, ref): R is the chordal mean of R_est R_ref^T (SVD projection),
// t aligns the centroids. Unlike position-only Umeyama it stays well posed
// when the camera mostly rotates in place (TUM fr1/rpy), so it is what plots
// of orientation use. Returns nullopt for an empty pair list.
std::optional<Similarity> align_by_poses(const Trajectory& est, const Trajectory& ref,
                                         const std::vector<std::pair<size_t, size_t>>& pairs);

// Applies a similarity to every pose: t -> s R t + t0, R -> R_align R.
Trajectory apply_similarity(const Trajectory& traj, const Similarity& S);

}  // namespace seamesh
