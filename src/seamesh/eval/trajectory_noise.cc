#include "seamesh/eval/trajectory_noise.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace seamesh {

Trajectory with_random_walk_drift(const Trajectory& traj, double mm_per_sqrt_s, double deg_per_sqrt_s,
                                  uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  Trajectory out = traj;
  Pose D = Pose::Identity();
  for (size_t k = 0; k < out.size(); ++k) {
    const double dt = k ? std::max(0.0, out[k].stamp_s - out[k - 1].stamp_s) : 0.0;
    const double st = 1e-3 * mm_per_sqrt_s * std::sqrt(dt), sr = deg_per_sqrt_s * M_PI / 180.0 * std::sqrt(dt);
    const Eigen::Vector3d w(sr * unit(rng), sr * unit(rng), sr * unit(rng));
    const Eigen::Vector3d t(st * unit(rng), st * unit(rng), st * unit(rng));
    Pose step = Pose::Identity();
    step.linear() = rotation_exp(w);
    step.translation() = t;
    D = step * D;
    out[k].T_world_cam = D * out[k].T_world_cam;
  }
  return out;
}

}  // namespace seamesh
