#pragma once
// Outlier rejection of mesh triangles (paper eq. 1-4), as pure functions.
#include <Eigen/Core>
#include <array>

namespace seamesh {

enum class TriangleVerdict { kKept, kRejected2d, kRejectedEdge3d, kRejectedAngle };

// Applies, in order:
//  eq. 1  max image edge length  > lp_px    -> kRejected2d
//  eq. 2  max 3D edge length     > max(lv_m, lv_rel * z_centroid) -> kRejectedEdge3d
//  eq. 3  |v_c . n| < grazing_d             -> kRejectedAngle
// px: the vertices' undistorted pixels; p_cam: the vertices in the camera
// frame (metres), so the camera centre is the origin and v_c is the unit ray
// to the centroid, n the unit normal. A degenerate (zero-area) triangle has
// no normal and is rejected by eq. 3.
TriangleVerdict classify_triangle(const std::array<Eigen::Vector2d, 3>& px, const std::array<Eigen::Vector3d, 3>& p_cam,
                                  double lp_px, double lv_m, double grazing_d, double lv_rel = 0.0);

// |v_c . n| of eq. 3 for a triangle in the camera frame (0 when degenerate).
double view_cosine(const std::array<Eigen::Vector3d, 3>& p_cam);

// The smallest angle of a triangle, degrees (0 when degenerate): slivers
// (MappingOptions::min_angle_deg).
double min_angle_deg(const std::array<Eigen::Vector3d, 3>& p);

// eq. 4: distance from `p` to the plane through v1 v2 v3 (absolute, metres).
// Returns +inf for a degenerate triangle (no plane: the point is "far").
double point_plane_distance(const Eigen::Vector3d& v1, const Eigen::Vector3d& v2, const Eigen::Vector3d& v3,
                            const Eigen::Vector3d& p);

// True when p lies inside or on the 2D triangle a b c (either orientation).
// Fills the barycentric weights of a, b, c when `bary` is not null.
bool point_in_triangle(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                       const Eigen::Vector2d& c, Eigen::Vector3d* bary = nullptr);

}  // namespace seamesh
