#include "seamesh/mapping/view_diagnostics.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"

namespace seamesh {

namespace {

bool valid(float d) { return std::isfinite(d) && d >= 0.1f && d <= 10.0f; }

void check_same(const cv::Mat& a, const cv::Mat& b, int type, const char* what) {
  if (b.size() != a.size() || b.type() != type)
    throw Error(fmt::format("view diagnostics: the {} image is {}x{} of type {}, expected {}x{} of type {}", what,
                            b.cols, b.rows, b.type(), a.cols, a.rows, type));
}

// Pixels within options.near_px of a depth discontinuity: a valid depth whose
// neighbour 2 px away (right or down) is valid and differs by more than the
// edge spread, both sides marked.
cv::Mat depth_edges(const cv::Mat& depth_m, const UncoveredOptions& o) {
  cv::Mat edge(depth_m.size(), CV_8U, cv::Scalar(0));
  constexpr int kStep = 2;
  for (int y = 0; y < depth_m.rows; ++y)
    for (int x = 0; x < depth_m.cols; ++x) {
      const float d = depth_m.at<float>(y, x);
      if (!valid(d)) continue;
      const auto test = [&](int qx, int qy) {
        if (qx >= depth_m.cols || qy >= depth_m.rows) return;
        const float q = depth_m.at<float>(qy, qx);
        if (!valid(q)) return;
        if (std::abs(q - d) > o.edge_abs_m + o.edge_rel * std::min(q, d)) edge.at<uchar>(y, x) = edge.at<uchar>(qy, qx) = 255;
      };
      test(x + kStep, y);
      test(x, y + kStep);
    }
  cv::dilate(edge, edge, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * o.near_px + 1, 2 * o.near_px + 1)));
  return edge;
}

// |cos| of the angle between the view ray and the surface normal at (x, y)
// from the depth 2 px around it; 1 where a neighbour has no depth.
double view_cosine_at(const cv::Mat& depth_m, const PinholeCamera& cam, int x, int y) {
  constexpr int k = 2;
  if (x < k || y < k || x + k >= depth_m.cols || y + k >= depth_m.rows) return 1.0;
  const auto P = [&](int u, int v) -> Eigen::Vector3d {
    const float d = depth_m.at<float>(v, u);
    return valid(d) ? cam.unproject_undistorted(Eigen::Vector2d(u, v), d) : Eigen::Vector3d::Constant(std::nan(""));
  };
  const Eigen::Vector3d c = P(x, y), l = P(x - k, y), r = P(x + k, y), u = P(x, y - k), d = P(x, y + k);
  if (!(c.allFinite() && l.allFinite() && r.allFinite() && u.allFinite() && d.allFinite())) return 1.0;
  const Eigen::Vector3d n = (r - l).cross(d - u);
  const double len = n.norm() * c.norm();
  return len > 0 ? std::abs(n.dot(c)) / len : 1.0;
}

}  // namespace

const char* uncovered_kind_name(UncoveredKind k) {
  switch (k) {
    case UncoveredKind::kBorder: return "border";
    case UncoveredKind::kDepthHole: return "depth_hole";
    case UncoveredKind::kDepthEdge: return "depth_edge";
    case UncoveredKind::kOblique: return "oblique";
    case UncoveredKind::kFar: return "far";
    case UncoveredKind::kOther: return "other";
    case UncoveredKind::kCount: break;
  }
  return "?";
}

const char* error_zone_name(ErrorZone z) {
  switch (z) {
    case ErrorZone::kOutline: return "outline";
    case ErrorZone::kDepthEdge: return "depth_edge";
    case ErrorZone::kFaceEdge: return "face_edge";
    case ErrorZone::kInterior: return "interior";
    case ErrorZone::kCount: break;
  }
  return "?";
}

UncoveredBreakdown classify_uncovered(const cv::Mat& depth_m, const cv::Mat& covered, const cv::Mat& inside_in,
                                      const PinholeCamera& camera, const UncoveredOptions& o, cv::Mat* kinds_out) {
  if (depth_m.empty() || depth_m.type() != CV_32F) throw Error("view diagnostics: the depth image must be CV_32F");
  check_same(depth_m, covered, CV_8U, "coverage mask");
  const cv::Mat inside = inside_in.empty() ? cv::Mat(depth_m.size(), CV_8U, cv::Scalar(255)) : inside_in;
  check_same(depth_m, inside, CV_8U, "image-region mask");
  // Distance to the image's edge or its empty corners.
  cv::Mat padded;
  cv::copyMakeBorder(inside != 0, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat dist;
  cv::distanceTransform(padded, dist, cv::DIST_L2, 3);
  dist = dist(cv::Rect(1, 1, depth_m.cols, depth_m.rows));
  // Pixels near one without depth (inside the image: the empty corners are the border's).
  cv::Mat hole(depth_m.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < depth_m.rows; ++y)
    for (int x = 0; x < depth_m.cols; ++x)
      if (inside.at<uchar>(y, x) && !valid(depth_m.at<float>(y, x))) hole.at<uchar>(y, x) = 255;
  cv::dilate(hole, hole, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * o.near_px + 1, 2 * o.near_px + 1)));
  const cv::Mat edge = depth_edges(depth_m, o);

  UncoveredBreakdown b;
  cv::Mat kinds(depth_m.size(), CV_8U, cv::Scalar(255));
  cv::Mat open(depth_m.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < depth_m.rows; ++y)
    for (int x = 0; x < depth_m.cols; ++x) {
      const float d = depth_m.at<float>(y, x);
      if (!valid(d)) continue;
      ++b.valid;
      if (covered.at<uchar>(y, x)) continue;
      ++b.uncovered;
      open.at<uchar>(y, x) = 255;
      UncoveredKind k = UncoveredKind::kOther;
      if (dist.at<float>(y, x) <= o.border_px)
        k = UncoveredKind::kBorder;
      else if (hole.at<uchar>(y, x))
        k = UncoveredKind::kDepthHole;
      else if (edge.at<uchar>(y, x))
        k = UncoveredKind::kDepthEdge;
      else if (view_cosine_at(depth_m, camera, x, y) < o.oblique_cos)
        k = UncoveredKind::kOblique;
      else if (d > o.far_m)
        k = UncoveredKind::kFar;
      ++b.by_kind[static_cast<size_t>(k)];
      kinds.at<uchar>(y, x) = static_cast<uchar>(k);
    }
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(open, labels, stats, centroids, 8, CV_32S);
  for (int i = 1; i < n; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area <= o.small_region_px) b.in_small_regions += static_cast<size_t>(area);
  }
  if (kinds_out) *kinds_out = kinds;
  return b;
}

double ErrorSplit::psnr_db(ErrorZone z) const {
  const size_t i = static_cast<size_t>(z);
  if (pixels[i] == 0) return std::nan("");
  const double mse = sum_sq[i] / (3.0 * static_cast<double>(pixels[i]));
  return mse > 0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : std::numeric_limits<double>::infinity();
}

double ErrorSplit::error_share(ErrorZone z) const {
  double total = 0;
  for (double s : sum_sq) total += s;
  return total > 0 ? sum_sq[static_cast<size_t>(z)] / total : 0.0;
}

void ErrorSplit::add(const ErrorSplit& o) {
  for (size_t z = 0; z < pixels.size(); ++z) {
    pixels[z] += o.pixels[z];
    sum_sq[z] += o.sum_sq[z];
  }
}

void UncoveredBreakdown::add(const UncoveredBreakdown& o) {
  valid += o.valid;
  uncovered += o.uncovered;
  in_small_regions += o.in_small_regions;
  for (size_t k = 0; k < by_kind.size(); ++k) by_kind[k] += o.by_kind[k];
}

ErrorSplit split_colour_error(const cv::Mat& render, const cv::Mat& real, const cv::Mat& mask, const cv::Mat& covered,
                              const cv::Mat& face_id, const cv::Mat& depth_m, const UncoveredOptions& o) {
  if (render.empty() || render.type() != CV_8UC3) throw Error("view diagnostics: the render must be CV_8UC3");
  check_same(render, real, CV_8UC3, "real");
  check_same(render, mask, CV_8U, "evaluation mask");
  check_same(render, covered, CV_8U, "coverage mask");
  check_same(render, face_id, CV_32S, "face id");
  check_same(render, depth_m, CV_32F, "depth");
  const cv::Mat edge = depth_edges(depth_m, o);
  ErrorSplit s;
  const int W = render.cols, H = render.rows;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (!mask.at<uchar>(y, x)) continue;
      bool outline = false, seam = false;
      const int f = face_id.at<int>(y, x);
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int u = x + dx, v = y + dy;
          if (u < 0 || v < 0 || u >= W || v >= H) continue;
          if (!covered.at<uchar>(v, u)) outline = true;
          else if (face_id.at<int>(v, u) != f) seam = true;
        }
      const ErrorZone z = outline ? ErrorZone::kOutline
                          : edge.at<uchar>(y, x) ? ErrorZone::kDepthEdge
                          : seam ? ErrorZone::kFaceEdge
                                 : ErrorZone::kInterior;
      const cv::Vec3b a = render.at<cv::Vec3b>(y, x), b = real.at<cv::Vec3b>(y, x);
      double sq = 0;
      for (int c = 0; c < 3; ++c) {
        const double d = double(a[c]) - b[c];
        sq += d * d;
      }
      ++s.pixels[static_cast<size_t>(z)];
      s.sum_sq[static_cast<size_t>(z)] += sq;
    }
  return s;
}

cv::Mat paint_uncovered(const cv::Mat& real_bgr, const cv::Mat& kinds) {
  check_same(real_bgr, kinds, CV_8U, "kinds");
  // B G R per kind: border yellow, hole blue, edge red, oblique magenta, far cyan, other green.
  static const cv::Vec3b kColour[] = {{0, 255, 255}, {255, 64, 0}, {0, 0, 255}, {255, 0, 255}, {255, 255, 0}, {0, 255, 0}};
  cv::Mat out = real_bgr.clone();
  for (int y = 0; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x) {
      const uchar k = kinds.at<uchar>(y, x);
      if (k >= static_cast<uchar>(UncoveredKind::kCount)) continue;
      cv::Vec3b& p = out.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) p[c] = static_cast<uchar>((p[c] + kColour[k][c]) / 2);
    }
  return out;
}

}  // namespace seamesh
