#pragma once
// Trajectory files: TUM, KITTI and EuRoC CSV.
//
// TUM: `stamp tx ty tz qx qy qz qw` per line, `#` comments, T_world_cam.
//   Written with exactly 8 columns and no trailing space: the stamp with 6
//   decimals, the rest with 9 significant digits or more.
// KITTI: 12 numbers per line, the 3x4 [R|t] of T_world_cam row-major, no
//   stamps; readers set stamp_s to the line index (0, 1, 2, ...).
// EuRoC CSV: `#timestamp [ns], p_x, p_y, p_z, q_w, q_x, q_y, q_z, ...`.
#include <string>

#include "seamesh/core/pose.h"

namespace seamesh {

enum class TrajectoryFormat { kAuto, kTum, kKitti, kEuroc };

// Parses "tum", "kitti", "euroc" or "auto". Throws Error on anything else.
TrajectoryFormat parse_trajectory_format(const std::string& name);

// kAuto looks at the first data line: 12 numbers -> KITTI, commas -> EuRoC,
// 8 numbers -> TUM. Throws IoError naming the file and line on a malformed
// line (wrong column count, non-number, a quaternion whose norm is not 1
// within kMaxQuaternionNormError) or an empty file. A stamp given twice is a
// warning naming both lines.
Trajectory read_trajectory(const std::string& path, TrajectoryFormat format = TrajectoryFormat::kAuto);
Trajectory read_tum(const std::string& path);
Trajectory read_kitti(const std::string& path);
Trajectory read_euroc(const std::string& path);

// Detects the format of a file without parsing it all.
TrajectoryFormat detect_trajectory_format(const std::string& path);

// Atomic writes. Throws IoError.
void write_tum(const std::string& path, const Trajectory& trajectory);
void write_kitti(const std::string& path, const Trajectory& trajectory);
// One TUM line (no newline), exactly 8 columns.
std::string format_tum_line(const StampedPose& pose);

}  // namespace seamesh
