#include "seamesh/mapping/triangle_filter.h"

#include <gtest/gtest.h>

#include <cmath>

namespace seamesh {
namespace {

constexpr double kLp = 60, kLv = 0.12, kD = 0.17;

TEST(TriangleFilter, FrontalSmallTriangleIsKept) {
  const std::array<Eigen::Vector2d, 3> px{{{100, 100}, {130, 100}, {100, 130}}};
  const std::array<Eigen::Vector3d, 3> p{{{0, 0, 1}, {0.05, 0, 1}, {0, 0.05, 1}}};
  EXPECT_EQ(classify_triangle(px, p, kLp, kLv, kD), TriangleVerdict::kKept);
}

TEST(TriangleFilter, Eq1LongImageEdgeIsRejected) {
  const std::array<Eigen::Vector2d, 3> px{{{100, 100}, {170, 100}, {100, 130}}};
  const std::array<Eigen::Vector3d, 3> p{{{0, 0, 1}, {0.05, 0, 1}, {0, 0.05, 1}}};
  EXPECT_EQ(classify_triangle(px, p, kLp, kLv, kD), TriangleVerdict::kRejected2d);
}

TEST(TriangleFilter, Eq2Long3dEdgeIsRejected) {
  // Small in the image but spanning a depth jump (foreground to background).
  const std::array<Eigen::Vector2d, 3> px{{{100, 100}, {120, 100}, {100, 120}}};
  const std::array<Eigen::Vector3d, 3> p{{{0, 0, 1}, {0.04, 0, 1}, {0, 0.1, 1.5}}};
  EXPECT_EQ(classify_triangle(px, p, kLp, kLv, kD), TriangleVerdict::kRejectedEdge3d);
}

TEST(TriangleFilter, Eq2LimitGrowsWithDepthWhenRelative) {
  // A fronto-parallel triangle with 0.25 m legs (0.35 m hypotenuse) at 5 m (about 26 px at fx 525):
  // the absolute limit alone rejects it, the depth-relative one keeps it,
  // and a depth jump is still rejected at that range.
  const std::array<Eigen::Vector2d, 3> px{{{100, 100}, {130, 100}, {100, 130}}};
  const std::array<Eigen::Vector3d, 3> far{{{0, 0, 5}, {0.25, 0, 5}, {0, 0.25, 5}}};
  EXPECT_EQ(classify_triangle(px, far, kLp, 0.12, kD), TriangleVerdict::kRejectedEdge3d);
  EXPECT_EQ(classify_triangle(px, far, kLp, 0.12, kD, 0.08), TriangleVerdict::kKept);
  const std::array<Eigen::Vector3d, 3> jump{{{0, 0, 4}, {0.3, 0, 4}, {0, 0.3, 5.5}}};
  EXPECT_EQ(classify_triangle(px, jump, kLp, 0.12, kD, 0.08), TriangleVerdict::kRejectedEdge3d);
  // Near the camera the relative part changes nothing: max(0.12, 0.08 * 1) = 0.12.
  const std::array<Eigen::Vector3d, 3> near{{{0, 0, 1}, {0.04, 0, 1}, {0, 0.1, 1.5}}};
  EXPECT_EQ(classify_triangle(px, near, kLp, 0.12, kD, 0.08), TriangleVerdict::kRejectedEdge3d);
}

TEST(TriangleFilter, Eq3GrazingTriangleIsRejected) {
  // A strip of floor seen almost edge-on: the normal is ~85 degrees from the ray.
  const double a = 85.0 * M_PI / 180.0;
  const Eigen::Vector3d c(0, 0, 1);
  const Eigen::Vector3d e1(0.05, 0, 0);                        // along x, perpendicular to the ray
  const Eigen::Vector3d e2(0, 0.05 * std::cos(a), 0.05 * std::sin(a));  // tilted away along the ray
  const std::array<Eigen::Vector3d, 3> p{{c, c + e1, c + e2}};
  const std::array<Eigen::Vector2d, 3> px{{{100, 100}, {125, 100}, {100, 102}}};
  EXPECT_LT(view_cosine(p), kD);
  EXPECT_EQ(classify_triangle(px, p, kLp, kLv, kD), TriangleVerdict::kRejectedAngle);
  // The same triangle at 60 degrees is kept.
  const double b = 30.0 * M_PI / 180.0;
  const std::array<Eigen::Vector3d, 3> q{{c, c + e1, c + Eigen::Vector3d(0, 0.05 * std::cos(b), 0.05 * std::sin(b))}};
  EXPECT_EQ(classify_triangle(px, q, kLp, kLv, kD), TriangleVerdict::kKept);
  // A degenerate triangle has no normal: rejected.
  const std::array<Eigen::Vector3d, 3> z{{c, c + e1, c + 2 * e1}};
  EXPECT_EQ(classify_triangle(px, z, kLp, kLv, kD), TriangleVerdict::kRejectedAngle);
}

TEST(TriangleFilter, Eq4PointPlaneDistance) {
  const Eigen::Vector3d a(0, 0, 1), b(1, 0, 1), c(0, 1, 1);
  EXPECT_NEAR(point_plane_distance(a, b, c, {0.2, 0.3, 1.05}), 0.05, 1e-12);
  EXPECT_NEAR(point_plane_distance(a, b, c, {5, -3, 0.9}), 0.1, 1e-12);
  EXPECT_TRUE(std::isinf(point_plane_distance(a, b, a, {0, 0, 0})));
}

TEST(TriangleFilter, PointInTriangleBothOrientations) {
  const Eigen::Vector2d a(0, 0), b(10, 0), c(0, 10);
  Eigen::Vector3d w;
  EXPECT_TRUE(point_in_triangle({2, 2}, a, b, c, &w));
  EXPECT_NEAR(w.sum(), 1.0, 1e-12);
  EXPECT_NEAR(w[1], 0.2, 1e-12);
  EXPECT_TRUE(point_in_triangle({2, 2}, a, c, b));
  EXPECT_FALSE(point_in_triangle({6, 6}, a, b, c));
  EXPECT_TRUE(point_in_triangle({5, 5}, a, b, c));  // on the edge
}

TEST(TriangleFilter, MinAngleOfRightIsoscelesEquilateralAndDegenerate) {
  EXPECT_NEAR(min_angle_deg({Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1, 0, 1), Eigen::Vector3d(0, 1, 1)}), 45.0, 1e-9);
  EXPECT_NEAR(min_angle_deg({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0.5, std::sqrt(0.75), 0)}),
              60.0, 1e-9);
  // A sliver: the third vertex 1 mm off the 1 m edge's middle.
  EXPECT_LT(min_angle_deg({Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1, 0, 1), Eigen::Vector3d(0.5, 0.001, 1)}), 0.2);
  EXPECT_EQ(min_angle_deg({Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1, 0, 1)}), 0.0);
}

}  // namespace
}  // namespace seamesh
