#include "seamesh/io/trajectory_io.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <fstream>
#include <unordered_map>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/io/text_table.h"

namespace seamesh {
namespace {

Pose checked_quaternion_pose(const Eigen::Vector3d& t, double qw, double qx, double qy, double qz,
                             const std::string& path, int line) {
  if (!is_rotation_quaternion(qw, qx, qy, qz))
    throw IoError(fmt::format("{}:{}: quaternion (qx qy qz qw) = ({} {} {} {}) has norm {:.6g}; a rotation's is 1", path,
                              line, qx, qy, qz, qw, quaternion_norm(qw, qx, qy, qz)));
  return make_pose(t, Eigen::Quaterniond(qw, qx, qy, qz));
}

// Warns once per repeated stamp, naming both lines: evaluation matches by
// time, so which of two poses with one stamp is used is arbitrary.
class DuplicateStampWarner {
 public:
  explicit DuplicateStampWarner(const std::string& path) : path_(path) {}
  void add(double stamp_s, int line) {
    const auto [it, fresh] = first_line_.emplace(stamp_s, line);
    if (fresh) return;
    if (++repeats_ <= kShown)
      spdlog::warn("{}:{}: stamp {:.9f} repeats line {}", path_, line, stamp_s, it->second);
  }
  ~DuplicateStampWarner() {
    if (repeats_ > kShown)
      spdlog::warn("{}: {} repeated stamps in all ({} shown)", path_, repeats_, kShown);
  }

 private:
  static constexpr int kShown = 5;
  std::string path_;
  std::unordered_map<double, int> first_line_;
  int repeats_ = 0;
};

void require_non_empty(const Trajectory& t, const std::string& path) {
  if (t.empty()) throw IoError(fmt::format("'{}' holds no poses", path));
}

}  // namespace

TrajectoryFormat parse_trajectory_format(const std::string& name) {
  if (name == "auto") return TrajectoryFormat::kAuto;
  if (name == "tum") return TrajectoryFormat::kTum;
  if (name == "kitti") return TrajectoryFormat::kKitti;
  if (name == "euroc") return TrajectoryFormat::kEuroc;
  throw Error(fmt::format("unknown trajectory format '{}' (expected auto, tum, kitti or euroc)", name));
}

TrajectoryFormat detect_trajectory_format(const std::string& path) {
  const auto rows = read_text_rows(path);
  if (rows.empty()) throw IoError(fmt::format("'{}' holds no poses", path));
  const size_t n = rows.front().fields.size();
  // EuRoC CSV separates with commas; TUM and KITTI with spaces.
  {
    std::ifstream f(path);
    std::string line;
    for (int i = 1; std::getline(f, line); ++i)
      if (i == rows.front().line_number) break;
    if (line.find(',') != std::string::npos) return TrajectoryFormat::kEuroc;
  }
  if (n == 12) return TrajectoryFormat::kKitti;
  if (n == 8) return TrajectoryFormat::kTum;
  throw IoError(fmt::format("{}:{}: {} columns; expected 8 (TUM), 12 (KITTI) or EuRoC CSV", path,
                            rows.front().line_number, n));
}

Trajectory read_tum(const std::string& path) {
  Trajectory out;
  DuplicateStampWarner duplicates(path);
  for (const auto& row : read_text_rows(path)) {
    if (row.fields.size() != 8)
      throw IoError(fmt::format("{}:{}: {} columns, a TUM line has 8 (stamp tx ty tz qx qy qz qw)", path,
                                row.line_number, row.fields.size()));
    double v[8];
    for (int i = 0; i < 8; ++i) v[i] = parse_double_field(row.fields[i], path, row.line_number);
    StampedPose p;
    p.stamp_s = v[0];
    p.T_world_cam = checked_quaternion_pose({v[1], v[2], v[3]}, v[7], v[4], v[5], v[6], path, row.line_number);
    duplicates.add(p.stamp_s, row.line_number);
    out.push_back(p);
  }
  require_non_empty(out, path);
  return out;
}

Trajectory read_kitti(const std::string& path) {
  Trajectory out;
  for (const auto& row : read_text_rows(path)) {
    if (row.fields.size() != 12)
      throw IoError(fmt::format("{}:{}: {} columns, a KITTI line has 12", path, row.line_number,
                                row.fields.size()));
    std::array<double, 12> v;
    for (int i = 0; i < 12; ++i) v[i] = parse_double_field(row.fields[i], path, row.line_number);
    StampedPose p;
    p.stamp_s = (double)out.size();
    p.T_world_cam = pose_from_kitti(v);
    out.push_back(p);
  }
  require_non_empty(out, path);
  return out;
}

Trajectory read_euroc(const std::string& path) {
  Trajectory out;
  DuplicateStampWarner duplicates(path);
  for (const auto& row : read_text_rows(path)) {
    if (row.fields.size() < 8)
      throw IoError(fmt::format("{}:{}: {} columns, a EuRoC line has at least 8 (t_ns, p xyz, q wxyz)", path,
                                row.line_number, row.fields.size()));
    double v[8];
    for (int i = 0; i < 8; ++i) v[i] = parse_double_field(row.fields[i], path, row.line_number);
    StampedPose p;
    p.stamp_s = v[0] * 1e-9;
    p.T_world_cam = checked_quaternion_pose({v[1], v[2], v[3]}, v[4], v[5], v[6], v[7], path, row.line_number);
    duplicates.add(p.stamp_s, row.line_number);
    out.push_back(p);
  }
  require_non_empty(out, path);
  return out;
}

Trajectory read_trajectory(const std::string& path, TrajectoryFormat format) {
  if (format == TrajectoryFormat::kAuto) format = detect_trajectory_format(path);
  switch (format) {
    case TrajectoryFormat::kTum: return read_tum(path);
    case TrajectoryFormat::kKitti: return read_kitti(path);
    case TrajectoryFormat::kEuroc: return read_euroc(path);
    default: break;
  }
  throw Error("read_trajectory: unreachable format");
}

std::string format_tum_line(const StampedPose& pose) {
  const auto v = pose_to_tum(pose.T_world_cam);
  return fmt::format("{:.6f} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g}", pose.stamp_s, v[0], v[1], v[2],
                     v[3], v[4], v[5], v[6]);
}

void write_tum(const std::string& path, const Trajectory& trajectory) {
  std::string text;
  text.reserve(trajectory.size() * 96);
  for (const auto& p : trajectory) {
    text += format_tum_line(p);
    text += '\n';
  }
  write_file_atomic(path, text);
}

void write_kitti(const std::string& path, const Trajectory& trajectory) {
  std::string text;
  for (const auto& p : trajectory) {
    const auto v = pose_to_kitti(p.T_world_cam);
    for (int i = 0; i < 12; ++i) text += fmt::format(i == 0 ? "{:.9g}" : " {:.9g}", v[i]);
    text += '\n';
  }
  write_file_atomic(path, text);
}

}  // namespace seamesh
