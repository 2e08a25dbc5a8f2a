#pragma once
// 2D Delaunay triangulation over plain Eigen/std types. CGAL stays inside
// delaunay.cc so that no other translation unit pays for its headers.
#include <Eigen/Core>
#include <vector>

namespace seamesh {

// Delaunay triangulation of `points` (any 2D coordinates, e.g. undistorted
// pixels). Returns triangles as indices into `points`, each positively
// oriented in the (x, y) coordinate system (counter-clockwise for y up, which
// is clockwise on screen for image coordinates with y down).
//
// Degenerate input is handled, not rejected:
//  - duplicate points (exactly equal coordinates) are one vertex; triangles
//    use the smallest index among the duplicates;
//  - fewer than 3 distinct points, or all points collinear: no triangles;
//  - cocircular points (e.g. a grid): some valid Delaunay triangulation.
// Non-finite points are ignored.
std::vector<Eigen::Vector3i> delaunay_triangulate(const std::vector<Eigen::Vector2d>& points);

}  // namespace seamesh
