#pragma once
// A rolling-shutter camera: its rows are exposed one after the other, so
// during a fast motion each row sees the scene from a slightly different
// pose. Row r is exposed at t + (r - mid_row) * line_s, t the time of the
// frame's pose T_world_cam (the middle row by default, as the tracker's
// rolling-shutter correction assumes); over one frame the camera moves with
// constant body velocity (omega, v), so the camera at row r, seen from the
// camera at the pose time, is
//   T_cam_camrow(tau) = [Exp(tau * omega) | tau * v],  tau = (r - mid_row) * line_s.
// Conventions: omega and v in the camera frame (x right, y down, z forward),
// R_world_cam(t + tau) = R_world_cam(t) * Exp(tau * omega) and
// t_world_cam(t + tau) = t_world_cam(t) + R_world_cam(t) * v * tau. Rows are
// raw (sensor) rows where the distortion is known, the pinhole rows otherwise
// (the renderer: a few pixels of distortion are ~0.1 ms).
//
// Used by the mesh mapper (back-project a sample with its row's pose, find a
// map point's row in a new frame) and by the renderer (the mesh as a rolling
// shutter camera would have seen it), so the evaluation compares like with
// like: the real images are rolling-shutter images.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "seamesh/core/pose.h"

namespace seamesh {

struct RollingShutter {
  double line_s = 0.0;   // row-to-row delay, seconds (0: global shutter); negative = rows read bottom-up
  double mid_row = 0.0;  // the row exposed at the pose's time
  // Rows of the image: a row outside [0, height - 1] (a point outside the
  // image, where a distortion model may send it anywhere) takes the time of
  // the nearest image row. 0: no limit.
  int height = 0;
  Eigen::Vector3d omega_cam_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_cam_m_s = Eigen::Vector3d::Zero();

  // Whether rows differ at all (a line time and some motion).
  bool active() const { return line_s != 0.0 && (omega_cam_rad_s.squaredNorm() > 0 || v_cam_m_s.squaredNorm() > 0); }
  // Time of a row relative to the pose, seconds.
  double row_time_s(double row) const {
    if (height > 0) row = row < 0 ? 0.0 : (row > height - 1 ? height - 1.0 : row);
    return (row - mid_row) * line_s;
  }
  // T_cam_camrow: the camera at `row`'s time in the frame of the camera at
  // the pose's time. Identity when inactive.
  Pose T_cam_camrow(double row) const;
};

// Where a point given in the camera at the pose's time (p_cam) is seen by the
// rolling-shutter camera: the row r whose camera projects the point onto row
// r, found by fixed-point iteration (a frame's rotation moves a point by a
// few pixels, so the map is a strong contraction: ~50x per round at 70 deg/s
// and 3e-5 s/row; it stops when a round moves the row by < 0.01 (then the
// row is right to ~2e-4) or after 4 rounds).
// `row_of(p)` is the camera's row of a point in a row camera's frame (raw or
// pinhole row); it is called only with p.z() > 0. Returns the point in the
// frame of the camera at that row, whose projection is then the point's pixel.
// An inactive model, or a point behind the camera (z <= 1e-6), gives p_cam.
template <class RowOf>
Eigen::Vector3d to_row_camera(const RollingShutter& rs, const Eigen::Vector3d& p_cam, RowOf row_of,
                              double* row_out = nullptr) {
  if (!rs.active() || p_cam.z() <= 1e-6) {
    if (row_out) *row_out = p_cam.z() > 1e-6 ? row_of(p_cam) : rs.mid_row;
    return p_cam;
  }
  double row = row_of(p_cam);
  Eigen::Vector3d p = p_cam;
  for (int it = 0; it < 4; ++it) {
    p = rs.T_cam_camrow(row).inverse() * p_cam;
    if (p.z() <= 1e-6) break;
    const double next = row_of(p);
    const bool done = std::abs(next - row) < 0.01;
    row = next;
    if (done) break;
  }
  p = rs.T_cam_camrow(row).inverse() * p_cam;
  if (row_out) *row_out = row;
  return p;
}

// The body velocity of a camera moving from pose a to pose b (b.stamp_s >
// a.stamp_s) at constant velocity: omega = Log(R_a^T R_b) / dt and v =
// R_a^T (t_b - t_a) / dt, camera frame. Zero when dt <= 0 or dt > max_dt_s
// (a gap says nothing about the motion within a frame).
void camera_velocity(const Pose& T_world_a, double stamp_a_s, const Pose& T_world_b, double stamp_b_s,
                     Eigen::Vector3d* omega_cam_rad_s, Eigen::Vector3d* v_cam_m_s, double max_dt_s = 0.2);

}  // namespace seamesh
