#include "seamesh/render/view_poses.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <sstream>

#include "seamesh/core/error.h"

namespace seamesh {
namespace {

// Whitespace-separated finite numbers; throws Error naming `what`.
std::vector<double> parse_numbers(const std::string& text, size_t count, const std::string& what,
                                  const std::string& layout) {
  std::istringstream in(text);
  std::vector<double> v;
  std::string token;
  while (in >> token) {
    size_t pos = 0;
    double x = NAN;
    try {
      x = std::stod(token, &pos);
    } catch (const std::exception&) {
      pos = 0;
    }
    if (pos != token.size()) throw Error(fmt::format("{}: '{}' is not a number (expected \"{}\")", what, token, layout));
    if (!std::isfinite(x)) throw Error(fmt::format("{}: '{}' is not finite (expected \"{}\")", what, token, layout));
    v.push_back(x);
  }
  if (v.size() != count)
    throw Error(fmt::format("{}: {} numbers given, expected {} (\"{}\")", what, v.size(), count, layout));
  return v;
}

// Field `i` of a CSV line as a finite number.
double csv_number(const std::vector<std::string>& f, size_t i, const std::string& where) {
  size_t pos = 0;
  double x = NAN;
  try {
    x = std::stod(f[i], &pos);
  } catch (const std::exception&) {
    pos = 0;
  }
  if (pos != f[i].size() || !std::isfinite(x))
    throw IoError(fmt::format("{}: column {} '{}' is not a finite number", where, i + 1, f[i]));
  return x;
}

const char* kMarkersHeader = "kind,label,code,x,y,z,nx,ny,nz,right_x,right_y,right_z,width_m,height_m";

}  // namespace

Pose parse_pose_text(const std::string& text, const std::string& what) {
  const std::vector<double> v = parse_numbers(text, 7, what, "tx ty tz qx qy qz qw");
  if (!is_rotation_quaternion(v[6], v[3], v[4], v[5]))
    throw Error(fmt::format("{}: the quaternion (qx qy qz qw) = ({} {} {} {}) has norm {:.4f}, not 1", what, v[3], v[4],
                            v[5], v[6], quaternion_norm(v[6], v[3], v[4], v[5])));
  return make_pose(Eigen::Vector3d(v[0], v[1], v[2]), Eigen::Quaterniond(v[6], v[3], v[4], v[5]));
}

Eigen::Vector3d parse_point_text(const std::string& text, const std::string& what) {
  const std::vector<double> v = parse_numbers(text, 3, what, "x y z");
  return {v[0], v[1], v[2]};
}

Pose look_at_pose(const Eigen::Vector3d& from_world, const Eigen::Vector3d& at_world,
                  const std::optional<Eigen::Vector3d>& up_world) {
  const Eigen::Vector3d d = at_world - from_world;
  if (d.norm() < 1e-9) throw Error("look-at: the camera position and the point looked at are the same");
  const Eigen::Vector3d z = d.normalized();
  Eigen::Vector3d up;
  if (up_world) {
    if (up_world->norm() == 0 || z.cross(up_world->normalized()).norm() < 1e-6)
      throw Error("look-at: the up direction is zero or parallel to the view direction");
    up = up_world->normalized();
  } else {
    // The first candidate not within ~25 degrees of the view axis.
    const Eigen::Vector3d candidates[3] = {Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitY(),
                                           Eigen::Vector3d::UnitX()};
    up = candidates[2];
    for (const auto& c : candidates)
      if (std::abs(c.dot(z)) < 0.9) {
        up = c;
        break;
      }
  }
  // Camera y points down: minus the part of `up` across the view axis.
  const Eigen::Vector3d y = -(up - up.dot(z) * z).normalized();
  const Eigen::Vector3d x = y.cross(z);
  Pose T = Pose::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = from_world;
  return T;
}

std::vector<Eigen::Vector3d> MarkerFace::corners_world() const {
  const Eigen::Vector3d up = normal_world.cross(text_right_world);
  const Eigen::Vector3d a = 0.5 * width_m * text_right_world, b = 0.5 * height_m * up;
  return {center_world - a - b, center_world + a - b, center_world + a + b, center_world - a + b};
}

std::vector<MarkerFace> read_markers_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(fmt::format("{}: cannot open the markers file", path));
  std::string line;
  if (!std::getline(in, line)) throw IoError(fmt::format("{}: empty file (expected the header '{}')", path, kMarkersHeader));
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != kMarkersHeader)
    throw IoError(fmt::format("{}:1: header '{}' is not the markers.csv header '{}'", path, line, kMarkersHeader));
  std::vector<MarkerFace> out;
  for (int n = 2; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::string where = fmt::format("{}:{}", path, n);
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, ',')) f.push_back(field);
    if (!line.empty() && line.back() == ',') f.emplace_back();
    if (f.size() != 14) throw IoError(fmt::format("{}: {} columns, expected 14", where, f.size()));
    MarkerFace m;
    m.kind = f[0];
    m.label = f[1];
    m.code = f[2];
    double v[11];
    for (size_t i = 0; i < 11; ++i) v[i] = csv_number(f, i + 3, where);
    m.center_world = {v[0], v[1], v[2]};
    const Eigen::Vector3d nrm(v[3], v[4], v[5]), right(v[6], v[7], v[8]);
    if (nrm.norm() < 1e-9 || right.norm() < 1e-9)
      throw IoError(fmt::format("{}: the normal or the text direction is zero", where));
    m.normal_world = nrm.normalized();
    m.text_right_world = right.normalized();
    if (std::abs(m.normal_world.dot(m.text_right_world)) > 0.05)
      throw IoError(fmt::format("{}: the text direction is not in the face's plane (cosine {:.3f} with the normal)",
                                where, m.normal_world.dot(m.text_right_world)));
    m.text_right_world = (m.text_right_world - m.text_right_world.dot(m.normal_world) * m.normal_world).normalized();
    m.width_m = v[9];
    m.height_m = v[10];
    if (m.width_m <= 0 || m.height_m <= 0) throw IoError(fmt::format("{}: width and height must be > 0", where));
    out.push_back(m);
  }
  return out;
}

Pose frontal_marker_pose(const MarkerFace& marker, double distance_m) {
  if (!(distance_m > 0)) throw Error(fmt::format("marker view distance {} m: must be > 0", distance_m));
  // Camera x along the text, y down the text (minus its up, n x right), z into the face.
  Pose T = Pose::Identity();
  T.linear().col(0) = marker.text_right_world;
  T.linear().col(1) = -marker.normal_world.cross(marker.text_right_world);
  T.linear().col(2) = -marker.normal_world;
  T.translation() = marker.center_world + distance_m * marker.normal_world;
  return T;
}

bool marker_in_view(const MarkerFace& marker, const PinholeCamera& camera, const Pose& T_world_cam,
                    double max_range_m, double max_angle_deg) {
  const Eigen::Vector3d to_cam = T_world_cam.translation() - marker.center_world;
  if (to_cam.norm() <= 0) return false;
  if (marker.normal_world.dot(to_cam.normalized()) < std::cos(max_angle_deg * M_PI / 180.0)) return false;
  const Pose T_cam_world = T_world_cam.inverse();
  for (const Eigen::Vector3d& c : marker.corners_world()) {
    const Eigen::Vector3d p = T_cam_world * c;
    if (p.z() <= 0 || p.z() > max_range_m) return false;
    const Eigen::Vector2d uv = camera.project_undistorted(p);
    if (uv.x() < 0 || uv.y() < 0 || uv.x() > camera.width() - 1 || uv.y() > camera.height() - 1) return false;
  }
  return true;
}

}  // namespace seamesh
