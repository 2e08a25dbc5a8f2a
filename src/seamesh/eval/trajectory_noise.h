#pragma once
// Trajectories with a known error, for measuring what a mapper does with an
// imperfect localisation (a drifting DVL/INS or odometry).
#include <cstdint>

#include "seamesh/core/pose.h"

namespace seamesh {

// The trajectory times a world-frame random walk: between consecutive poses
// dt apart, a step of N(0, (mm_per_sqrt_s * 1e-3)^2 dt) per translation axis
// and N(0, (deg_per_sqrt_s * pi / 180)^2 dt) per rotation axis, so the error
// grows as the square root of time, as an integrated velocity's does.
// T_world_cam(k) <- D(k) * T_world_cam(k), D(k) = step(k) * D(k - 1), D(0) = I.
// Deterministic for a seed. Poses must be in time order.
Trajectory with_random_walk_drift(const Trajectory& traj, double mm_per_sqrt_s, double deg_per_sqrt_s,
                                  uint32_t seed = 7);

}  // namespace seamesh
