#pragma once
// Mapping a dataset with poses from elsewhere (ground truth, another SLAM
// system): `seamesh map`, `seamesh eval map`, the benchmark and the
// end-to-end test. Each frame is its own anchor.
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/pose.h"
#include "seamesh/io/dataset.h"
#include "seamesh/mapping/mesh_mapper.h"
#include "seamesh/core/rolling_shutter.h"

namespace seamesh {

// Pose of a trajectory at a stamp: interpolated (slerp + linear) between the
// two poses around it when both are within max_dt_s, else the nearest within
// max_dt_s, else nullopt. Sorted once; lookups are O(log n).
class PoseLookup {
 public:
  explicit PoseLookup(Trajectory trajectory);
  std::optional<Pose> at(double stamp_s, double max_dt_s) const;
  size_t size() const { return traj_.size(); }

 private:
  Trajectory traj_;
};

// The rolling shutter of a frame at stamp_s: the body velocity is the
// trajectory's central difference over +-10 ms (interpolated between its
// poses; zero where it has none), rows of `camera`'s image, the middle row at
// the pose. For the mapper (MapperInput velocities) and for rendering a view
// as the camera saw it (evaluate_fidelity).
RollingShutter rolling_shutter_at(const PoseLookup& poses, double stamp_s, const PinholeCamera& camera, double line_s,
                                  double max_pose_dt_s = 0.02);

struct OfflineMapResult;

struct OfflineMapOptions {
  double max_pose_dt_s = 0.02;        // frames without a pose this close are skipped
  size_t first = 0, last = SIZE_MAX;  // frame range [first, last)
  // Back-project depth with the pose at the depth image's stamp
  // (MapperInput::T_world_cam_depth) where it differs from the colour stamp.
  // Off by default: on TUM it made the depth error worse, as the sensor's
  // true depth-to-colour delay is not what its stamps say (docs/results.md).
  bool depth_time_poses = false;
  // Added to every depth stamp before its pose is looked up, seconds: a
  // sensor's depth-to-colour delay that its stamps do not show. 0 = trust
  // the stamps.
  double depth_stamp_offset_s = 0.0;
  // Frames for which this returns false are not mapped (e.g. held out for
  // evaluation). Empty: every frame.
  std::function<bool(size_t)> use_frame;
  // Enhanced image of a frame (the `color` the mapper samples and textures);
  // empty: the raw image. The raw image is passed as color_raw.
  std::function<cv::Mat(const RgbdFrame&)> enhance;
  // Called after each mapped frame with the result so far (progress,
  // periodic writes of the map).
  std::function<void(const OfflineMapResult&)> on_frame;
};

struct OfflineMapResult {
  std::unique_ptr<MeshMapper> mapper;
  std::vector<MappingFrameStats> stats;
  // The poses the frames were mapped with, in order: the given ones, or
  // with Mapping.refine_poses the refined ones.
  Trajectory trajectory;
  std::vector<size_t> frames;   // their dataset indices
  size_t skipped_no_pose = 0;
};

// Maps frames [first, last) of `dataset`. Throws what the dataset and the
// mapper throw (IoError naming a file, Error naming a frame).
OfflineMapResult map_with_poses(const Dataset& dataset, const PinholeCamera& camera, const MappingOptions& options,
                                const PoseLookup& poses, const OfflineMapOptions& run = {});

// The pose at stamp_s in the frame of the map: the given pose (from
// `given`, the lookup the map was made with), corrected as the mapped frame
// nearest in time was corrected (T_mapped * T_given^-1 of that frame), so a
// frame that was not mapped (held out) is rendered where the map is. For a
// mapped frame this is its mapped pose; without Mapping.refine_poses, the
// given pose. nullopt where `given` has no pose within max_dt_s.
std::optional<Pose> pose_in_map(const OfflineMapResult& result, const PoseLookup& given, double stamp_s,
                                double max_dt_s = 0.02);

}  // namespace seamesh
