#pragma once
// A tracked frame: ORB keypoints with depth, undistorted, on a search grid.
#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "seamesh/core/camera.h"
#include "seamesh/core/pose.h"
#include "seamesh/tracking/orb_extractor.h"

namespace seamesh::tracking {

class MapPoint;

// Per-keypoint observation data shared by frames and keyframes.
struct Features {
  std::vector<Eigen::Vector2d> px;     // undistorted pixel (ideal pinhole)
  std::vector<int> octave;             // pyramid level
  std::vector<float> angle_deg;        // keypoint orientation
  std::vector<double> depth_m;         // <= 0: no depth
  std::vector<double> u_right;         // virtual right-camera u = u - bf / depth; < 0: none
  cv::Mat descriptors;                 // N x 32 CV_8U
  // As exposed, before any rolling-shutter correction: the undistorted pixel
  // and the raw row (px differs from px_exposed only with a rolling shutter).
  std::vector<Eigen::Vector2d> px_exposed;
  std::vector<float> row_raw;
  size_t size() const { return px.size(); }
};

// Fixed search grid over the undistorted image bounds.
class FeatureGrid {
 public:
  void build(const Features& f, double min_x, double max_x, double min_y, double max_y);
  // Indices of the features (as built) within radius r (a square window) of
  // (u, v) on levels [min_level, max_level] (a bound < 0: none), in
  // increasing index within each cell, cells row by row; into `out`, which
  // is cleared first and reused across calls.
  void in_area(double u, double v, double r, int min_level, int max_level, std::vector<int>& out) const;
  bool inside(double u, double v) const { return u >= min_x_ && u < max_x_ && v >= min_y_ && v < max_y_; }
  double min_x() const { return min_x_; }
  double max_x() const { return max_x_; }
  double min_y() const { return min_y_; }
  double max_y() const { return max_y_; }

 private:
  static constexpr int kCols = 64, kRows = 48;
  // A feature as the search reads it, stored by cell (rows of cells in
  // order): the features of cell c are entries_[start_[c], start_[c + 1]).
  struct Entry {
    double x, y;
    int index, octave;
  };
  double min_x_ = 0, max_x_ = 0, min_y_ = 0, max_y_ = 0, inv_w_ = 0, inv_h_ = 0;
  std::vector<int> start_;
  std::vector<Entry> entries_;
};

// Camera data every frame and keyframe needs.
struct FrameCamera {
  PinholeCamera camera;
  double bf = 40.0;          // baseline x fx of the virtual stereo pair, pixel-metres
  double th_depth_m = 3.0;   // points closer than this are "close" (reliable depth)
  int depth_edge_px = 0;     // keypoints this close to an occlusion edge get no depth (lookup_depth)
  ScalePyramid pyramid;
  double min_x = 0, max_x = 0, min_y = 0, max_y = 0;  // undistorted image bounds
  static FrameCamera make(const PinholeCamera& cam, double bf, double th_depth_m, const ScalePyramid& pyr);
  // Projects a world point seen from T_cam_world: undistorted pixel, the
  // virtual right-image coordinate u - bf / z and the depth z. False when the
  // point is behind the camera or outside the image bounds.
  bool project(const Pose& T_cam_world, const Eigen::Vector3d& p_world, Eigen::Vector2d& px, double& u_right,
               double& depth) const;
};

struct Frame {
  long id = -1;
  double stamp_s = 0;
  Features features;
  FeatureGrid grid;
  std::vector<std::shared_ptr<MapPoint>> points;  // matched map point per keypoint, or null
  std::vector<char> outlier;
  Pose T_cam_world = Pose::Identity();
  bool has_pose = false;
  std::shared_ptr<const FrameCamera> cam;
  cv::Mat gray_small;  // tiny grey image for place recognition

  size_t size() const { return features.size(); }
  Eigen::Vector3d camera_center() const { return T_cam_world.inverse().translation(); }
  // Back-projected point of keypoint i in the world frame (needs depth).
  Eigen::Vector3d unproject_world(int i) const;
  // True when p_world projects inside the image in front of the camera;
  // writes the undistorted pixel and the virtual right u.
  bool project(const Eigen::Vector3d& p_world, Eigen::Vector2d& px, double& u_right, double& depth) const;
};

// Camera motion while one RGB-D frame was captured, predicted by the
// tracker's constant-velocity model. Both corrections need the motion, which
// is known only once tracking runs, so the first frames get none.
struct CaptureMotion {
  // Colour exposure (of the middle row) -> depth exposure: maps points in the
  // camera frame at the colour stamp to the camera frame at the depth stamp.
  // RGB-D sensors capture the two up to a frame interval apart; under fast
  // rotation a keypoint then sits pixels away in the depth image, which at a
  // depth edge (where corners are) reads the wrong surface. Null: same instant.
  const Pose* T_depth_color = nullptr;
  // Rotation rate of the camera, rad/s, as the rotation vector per second of
  // T_cam(t+dt)_cam(t) (points in the earlier camera frame to the later one).
  Eigen::Vector3d rotation_rate = Eigen::Vector3d::Zero();
  // Rolling shutter: seconds between the exposures of consecutive rows, rows
  // read top to bottom (0: global shutter). A keypoint in row v was exposed
  // (v - H/2) * line_s after the middle row; its ray is rotated back to the
  // middle-row instant, the one the frame's pose and stamp stand for.
  double line_s = 0;
};

// Builds a frame: ORB on the grey image, depth read at each raw keypoint
// (median of the 3x3 valid neighbours would blur edges, so the pixel itself),
// undistortion, grid. `motion` (may be null: none) corrects the keypoints for
// the rolling shutter and the depth lookup for the colour-depth offset (see
// CaptureMotion). Throws seamesh::Error naming the frame when the image is
// empty or its size differs from the camera's.
Frame make_frame(long id, double stamp_s, const cv::Mat& bgr, const cv::Mat& depth_m, const OrbExtractor& orb,
                 std::shared_ptr<const FrameCamera> cam, const std::string& name,
                 const CaptureMotion* motion = nullptr);

// The undistorted pixel a keypoint at raw row `row_px` (undistorted position
// px_undist) would have had if its row had been exposed with the middle row,
// rotating its ray back by rotation_rate * (row_px - H/2) * line_s (the
// rotation-only case of core/rolling_shutter.h, with body rate -rotation_rate).
// Unchanged when there is no motion or the ray would turn behind the camera.
Eigen::Vector2d rolling_shutter_correct(const PinholeCamera& camera, const Eigen::Vector2d& px_undist, double row_px,
                                        const Eigen::Vector3d& rotation_rate, double line_s);

// Re-applies the rolling-shutter correction of every keypoint of f with a new
// rotation rate (rad/s, as CaptureMotion), typically the one measured once f
// is tracked; updates px, u_right and the grid.
void recorrect_rolling_shutter(Frame& f, const Eigen::Vector3d& rotation_rate, double line_s);

// A depth this share nearer or farther than a keypoint's own is another
// surface (an occlusion edge), not the slope of the same one.
constexpr float kDepthEdgeStep = 0.1f;

// True when the depth image holds, within radius_px (a square) of pixel
// (u, v), a valid depth more than kDepthEdgeStep nearer or farther than d.
bool on_depth_edge(const cv::Mat& depth_m, int u, int v, float d, int radius_px);

// Depth of the point seen at undistorted pixel px_undist (colour camera),
// read from a depth image registered to the raw (distorted) colour image and
// exposed with camera motion T_depth_color (null: same instant). Returns
// <= 0 when there is no valid depth (NaN, <= 5 cm, outside the image) and,
// with edge_px > 0, on an occlusion edge (on_depth_edge): there the depth may
// be either surface's, and a corner made by two surfaces moves with the
// viewpoint (and in water the restoration's gain jumps across it).
double lookup_depth(const PinholeCamera& camera, const cv::Mat& depth_m, const Eigen::Vector2d& px_raw,
                    const Eigen::Vector2d& px_undist, const Pose* T_depth_color, int edge_px = 0);

}  // namespace seamesh::tracking
