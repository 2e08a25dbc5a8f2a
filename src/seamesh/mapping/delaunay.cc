#include "seamesh/mapping/delaunay.h"

// The only file that includes CGAL.
#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace seamesh {
namespace {
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, Kernel>;
using Tds = CGAL::Triangulation_data_structure_2<Vb>;
using Dt = CGAL::Delaunay_triangulation_2<Kernel, Tds>;
}  // namespace

std::vector<Eigen::Vector3i> delaunay_triangulate(const std::vector<Eigen::Vector2d>& points) {
  std::vector<Eigen::Vector3i> out;
  if (points.size() < 3) return out;
  // Sort indices by coordinates so duplicates are adjacent and the smallest
  // index of each group is the one inserted: the result is deterministic
  // whatever order CGAL's spatial sort visits them in.
  std::vector<int> order;
  order.reserve(points.size());
  for (int i = 0; i < static_cast<int>(points.size()); ++i)
    if (std::isfinite(points[i].x()) && std::isfinite(points[i].y())) order.push_back(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const auto& pa = points[a];
    const auto& pb = points[b];
    if (pa.x() != pb.x()) return pa.x() < pb.x();
    if (pa.y() != pb.y()) return pa.y() < pb.y();
    return a < b;
  });
  std::vector<std::pair<Kernel::Point_2, int>> input;
  input.reserve(order.size());
  for (size_t k = 0; k < order.size(); ++k) {
    if (k > 0 && points[order[k]] == points[order[k - 1]]) continue;
    const auto& p = points[order[k]];
    input.emplace_back(Kernel::Point_2(p.x(), p.y()), order[k]);
  }
  if (input.size() < 3) return out;

  Dt dt;
  dt.insert(input.begin(), input.end());
  if (dt.dimension() < 2) return out;
  out.reserve(static_cast<size_t>(dt.number_of_faces()));
  for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f)
    out.emplace_back(f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info());
  return out;
}

}  // namespace seamesh
