#include "seamesh/mapping/offline_mapping.h"

#include <algorithm>
#include <cmath>
#include <Eigen/Geometry>

#include "seamesh/mapping/pose_interpolation.h"

namespace seamesh {

PoseLookup::PoseLookup(Trajectory trajectory) : traj_(std::move(trajectory)) {
  std::stable_sort(traj_.begin(), traj_.end(),
                   [](const StampedPose& a, const StampedPose& b) { return a.stamp_s < b.stamp_s; });
}

std::optional<Pose> PoseLookup::at(double stamp_s, double max_dt_s) const {
  if (traj_.empty()) return std::nullopt;
  auto it = std::lower_bound(traj_.begin(), traj_.end(), stamp_s,
                             [](const StampedPose& p, double s) { return p.stamp_s < s; });
  // Between two poses both within max_dt: interpolate (slerp), which matters
  // for fast rotations (TUM fr1: 10 ms at 50 deg/s is 4 px).
  if (it != traj_.end() && it != traj_.begin()) {
    const StampedPose& a = *(it - 1);
    const StampedPose& b = *it;
    if (stamp_s - a.stamp_s <= max_dt_s && b.stamp_s - stamp_s <= max_dt_s && b.stamp_s > a.stamp_s) {
      return interpolate_pose(a, b, stamp_s);
    }
  }
  const StampedPose* best = nullptr;
  if (it != traj_.end()) best = &*it;
  if (it != traj_.begin()) {
    const StampedPose* prev = &*(it - 1);
    if (!best || std::abs(prev->stamp_s - stamp_s) <= std::abs(best->stamp_s - stamp_s)) best = prev;
  }
  if (!best || std::abs(best->stamp_s - stamp_s) > max_dt_s) return std::nullopt;
  return best->T_world_cam;
}

RollingShutter rolling_shutter_at(const PoseLookup& poses, double stamp_s, const PinholeCamera& camera, double line_s,
                                  double max_pose_dt_s) {
  RollingShutter rs;
  rs.line_s = line_s;
  rs.mid_row = 0.5 * camera.height();
  rs.height = camera.height();
  const double h = 0.01;
  const auto a = poses.at(stamp_s - h, max_pose_dt_s), b = poses.at(stamp_s + h, max_pose_dt_s);
  if (a && b) camera_velocity(*a, stamp_s - h, *b, stamp_s + h, &rs.omega_cam_rad_s, &rs.v_cam_m_s);
  return rs;
}

OfflineMapResult map_with_poses(const Dataset& dataset, const PinholeCamera& camera, const MappingOptions& options,
                                const PoseLookup& poses, const OfflineMapOptions& run) {
  OfflineMapResult r;
  r.mapper = std::make_unique<MeshMapper>(camera, options);
  const size_t last = std::min(run.last, dataset.size());
  for (size_t i = run.first; i < last; ++i) {
    if (run.use_frame && !run.use_frame(i)) continue;
    const auto T = poses.at(dataset.stamp_s(i), run.max_pose_dt_s);
    if (!T) {
      ++r.skipped_no_pose;
      continue;
    }
    const RgbdFrame f = dataset.load(i);
    MapperInput in;
    in.frame_index = static_cast<int>(i);
    in.stamp_s = f.stamp_s;
    in.color = run.enhance ? run.enhance(f) : f.color;
    if (run.enhance) in.color_raw = f.color;
    in.depth_m = f.depth_m;
    in.T_world_cam = *T;
    const double depth_stamp_s = f.depth_stamp_s + run.depth_stamp_offset_s;
    if (run.depth_time_poses && depth_stamp_s != f.stamp_s) {
      // The depth image's own pose; without one close enough, the colour pose.
      if (const auto Td = poses.at(depth_stamp_s, run.max_pose_dt_s)) in.T_world_cam_depth = *Td;
    }
    if (options.rolling_shutter_line_s != 0) {
      const RollingShutter rs = rolling_shutter_at(poses, f.stamp_s, camera, options.rolling_shutter_line_s,
                                                   run.max_pose_dt_s);
      in.omega_cam_rad_s = rs.omega_cam_rad_s;
      in.v_cam_m_s = rs.v_cam_m_s;
    }
    in.anchor_id = static_cast<int>(i);
    in.T_world_anchor = *T;
    r.stats.push_back(r.mapper->integrate(in));
    r.trajectory.push_back({f.stamp_s, r.stats.back().T_world_cam});  // refined with Mapping.refine_poses
    r.frames.push_back(i);
    if (run.on_frame) run.on_frame(r);
  }
  return r;
}

std::optional<Pose> pose_in_map(const OfflineMapResult& result, const PoseLookup& given, double stamp_s,
                                double max_dt_s) {
  const auto T = given.at(stamp_s, max_dt_s);
  if (!T || result.trajectory.empty()) return T;
  const auto it = std::lower_bound(result.trajectory.begin(), result.trajectory.end(), stamp_s,
                                   [](const StampedPose& p, double s) { return p.stamp_s < s; });
  auto best = it == result.trajectory.end() ? it - 1 : it;
  if (it != result.trajectory.begin() && std::abs((it - 1)->stamp_s - stamp_s) < std::abs(best->stamp_s - stamp_s))
    best = it - 1;
  if (best->stamp_s == stamp_s) return best->T_world_cam;
  const auto Tg = given.at(best->stamp_s, max_dt_s);
  if (!Tg) return T;
  return best->T_world_cam * Tg->inverse() * *T;
}

}  // namespace seamesh
