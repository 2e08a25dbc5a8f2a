#include "seamesh/mapping/triangle_filter.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace seamesh {

double view_cosine(const std::array<Eigen::Vector3d, 3>& p) {
  const Eigen::Vector3d n = (p[1] - p[0]).cross(p[2] - p[0]);
  const Eigen::Vector3d c = (p[0] + p[1] + p[2]) / 3.0;
  const double nn = n.norm(), cn = c.norm();
  if (nn <= 0 || cn <= 0) return 0.0;
  return std::abs(n.dot(c)) / (nn * cn);
}

TriangleVerdict classify_triangle(const std::array<Eigen::Vector2d, 3>& px, const std::array<Eigen::Vector3d, 3>& p,
                                  double lp_px, double lv_m, double grazing_d, double lv_rel) {
  const double e2 = std::max({(px[1] - px[0]).squaredNorm(), (px[2] - px[1]).squaredNorm(),
                              (px[0] - px[2]).squaredNorm()});
  if (e2 > lp_px * lp_px) return TriangleVerdict::kRejected2d;
  const double e3 = std::max({(p[1] - p[0]).squaredNorm(), (p[2] - p[1]).squaredNorm(),
                              (p[0] - p[2]).squaredNorm()});
  const double lv = std::max(lv_m, lv_rel * (p[0].z() + p[1].z() + p[2].z()) / 3.0);
  if (e3 > lv * lv) return TriangleVerdict::kRejectedEdge3d;
  if (!(view_cosine(p) >= grazing_d)) return TriangleVerdict::kRejectedAngle;
  return TriangleVerdict::kKept;
}

double point_plane_distance(const Eigen::Vector3d& v1, const Eigen::Vector3d& v2, const Eigen::Vector3d& v3,
                            const Eigen::Vector3d& p) {
  const Eigen::Vector3d n = (v2 - v1).cross(v3 - v1);
  const double nn = n.norm();
  if (nn <= 0) return std::numeric_limits<double>::infinity();
  return std::abs(n.dot(p - v1)) / nn;
}

bool point_in_triangle(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                       const Eigen::Vector2d& c, Eigen::Vector3d* bary) {
  const double det = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
  if (det == 0) return false;
  const double l1 = ((b.x() - p.x()) * (c.y() - p.y()) - (c.x() - p.x()) * (b.y() - p.y())) / det;
  const double l2 = ((c.x() - p.x()) * (a.y() - p.y()) - (a.x() - p.x()) * (c.y() - p.y())) / det;
  const double l3 = 1.0 - l1 - l2;
  if (bary) *bary = {l1, l2, l3};
  return l1 >= 0 && l2 >= 0 && l3 >= 0;
}

double min_angle_deg(const std::array<Eigen::Vector3d, 3>& p) {
  double best = 180.0;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d u = p[(k + 1) % 3] - p[k], w = p[(k + 2) % 3] - p[k];
    const double nu = u.norm(), nw = w.norm();
    if (nu == 0 || nw == 0) return 0.0;
    best = std::min(best, std::acos(std::clamp(u.dot(w) / (nu * nw), -1.0, 1.0)) * 180.0 / M_PI);
  }
  return best;
}

}  // namespace seamesh
