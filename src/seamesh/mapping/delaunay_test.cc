#include "seamesh/mapping/delaunay.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
#include <set>

namespace seamesh {
namespace {

double orient(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
}

// > 0 when d is strictly inside the circumcircle of the ccw triangle a b c.
double in_circle(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, const Eigen::Vector2d& d) {
  Eigen::Matrix3d m;
  const Eigen::Vector2d A = a - d, B = b - d, C = c - d;
  m << A.x(), A.y(), A.squaredNorm(), B.x(), B.y(), B.squaredNorm(), C.x(), C.y(), C.squaredNorm();
  return m.determinant();
}

double convex_hull_area(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) { return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y(); });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return 0;
  std::vector<Eigen::Vector2d> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && orient(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && orient(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  double a = 0;
  for (size_t i = 0; i < h.size(); ++i) a += h[i].x() * h[(i + 1) % h.size()].y() - h[(i + 1) % h.size()].x() * h[i].y();
  return std::abs(a) / 2;
}

// Brute force: every triangle ccw, non-degenerate, with no input point
// strictly inside its circumcircle; triangles tile the convex hull.
void expect_delaunay(const std::vector<Eigen::Vector2d>& pts, const std::vector<Eigen::Vector3i>& tris) {
  double area = 0;
  double scale = 0;
  for (const auto& p : pts) scale = std::max(scale, p.cwiseAbs().maxCoeff());
  const double tol = 1e-9 * std::pow(std::max(scale, 1.0), 4);
  std::set<std::array<int, 3>> seen;
  for (const auto& t : tris) {
    const double o = orient(pts[t[0]], pts[t[1]], pts[t[2]]);
    ASSERT_GT(o, 0) << "triangle not positively oriented";
    area += o / 2;
    std::array<int, 3> key{t[0], t[1], t[2]};
    std::sort(key.begin(), key.end());
    EXPECT_TRUE(seen.insert(key).second) << "duplicate triangle";
    for (const auto& d : pts) EXPECT_LE(in_circle(pts[t[0]], pts[t[1]], pts[t[2]], d), tol) << "point inside a circumcircle";
  }
  EXPECT_NEAR(area, convex_hull_area(pts), 1e-6 * std::max(1.0, area));
}

TEST(Delaunay, RandomPointsHaveEmptyCircumcircles) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 640);
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i < 300; ++i) pts.emplace_back(u(rng), u(rng) * 0.75);
  const auto tris = delaunay_triangulate(pts);
  expect_delaunay(pts, tris);
  EXPECT_GT(tris.size(), 500u);
}

TEST(Delaunay, DuplicatesUseTheSmallestIndex) {
  std::vector<Eigen::Vector2d> pts = {{0, 0}, {10, 0}, {0, 10}, {10, 10}, {10, 0}, {0, 0}, {5, 4}};
  const auto tris = delaunay_triangulate(pts);
  expect_delaunay(pts, tris);
  EXPECT_EQ(tris.size(), 4u);  // 5 distinct points, 4 on the hull: 2n - 2 - h = 4
  for (const auto& t : tris)
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(t[k] != 4 && t[k] != 5) << "a duplicate's larger index was used";
}

TEST(Delaunay, CollinearAndTinyInputsGiveNoTriangles) {
  EXPECT_TRUE(delaunay_triangulate({}).empty());
  EXPECT_TRUE(delaunay_triangulate({{0, 0}, {1, 1}}).empty());
  EXPECT_TRUE(delaunay_triangulate({{0, 0}, {1, 1}, {2, 2}, {3, 3}, {1, 1}}).empty());
  EXPECT_TRUE(delaunay_triangulate({{0, 0}, {0, 0}, {0, 0}}).empty());
  // Collinear points plus one off the line: a fan, still Delaunay.
  std::vector<Eigen::Vector2d> pts = {{0, 0}, {1, 0}, {2, 0}, {3, 0}, {1.5, 5}};
  const auto tris = delaunay_triangulate(pts);
  expect_delaunay(pts, tris);
  EXPECT_EQ(tris.size(), 3u);
}

TEST(Delaunay, GridOfCocircularPoints) {
  std::vector<Eigen::Vector2d> pts;
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 15; ++x) pts.emplace_back(10.0 * x, 10.0 * y);
  const auto tris = delaunay_triangulate(pts);
  expect_delaunay(pts, tris);
  EXPECT_EQ(tris.size(), 2u * 14 * 11);
}

TEST(Delaunay, NonFinitePointsAreIgnored) {
  std::vector<Eigen::Vector2d> pts = {{0, 0}, {10, 0}, {std::nan(""), 3}, {0, 10}};
  const auto tris = delaunay_triangulate(pts);
  ASSERT_EQ(tris.size(), 1u);
  for (int k = 0; k < 3; ++k) EXPECT_NE(tris[0][k], 2);
}

}  // namespace
}  // namespace seamesh
