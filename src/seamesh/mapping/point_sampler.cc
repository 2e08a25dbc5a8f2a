#include "seamesh/mapping/point_sampler.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"

namespace seamesh {

namespace {
inline int reflect101(int i, int n) { return i < 0 ? -i : (i >= n ? 2 * n - 2 - i : i); }

// out[x] = in[x] + in[x + 1] + in[x + 2] (in: the row padded by one on each side).
void row_sum3(const float* __restrict in, float* __restrict out, int n) {
  for (int x = 0; x < n; ++x) out[x] = in[x] + in[x + 1] + in[x + 2];
}

// One row of the response from the row sums of three rows (the block's
// covariance) as OpenCV's calcMinEigenVal: the smaller eigenvalue of
// [[sxx, sxy], [sxy, syy]] with sxx, syy halved.
void min_eigen_row(const float* __restrict xa, const float* __restrict xb, const float* __restrict xc,
                   const float* __restrict ca, const float* __restrict cb, const float* __restrict cc,
                   const float* __restrict ya, const float* __restrict yb, const float* __restrict yc,
                   float* __restrict out, int n) {
  for (int x = 0; x < n; ++x) {
    const float sxx = 0.5f * (xa[x] + xb[x] + xc[x]);
    const float sxy = ca[x] + cb[x] + cc[x];
    const float syy = 0.5f * (ya[x] + yb[x] + yc[x]);
    const float d = sxx - syy;
    out[x] = (sxx + syy) - std::sqrt(d * d + sxy * sxy);
  }
}
}  // namespace

void corner_min_eigen_3x3(const cv::Mat& gray, cv::Mat& response, double* max_response, double* sharpness) {
  if (gray.type() != CV_8UC1 || gray.cols < 2 || gray.rows < 2)
    throw Error("mapping: corner_min_eigen_3x3 needs a grey 8-bit image of at least 2x2 pixels");
  const int W = gray.cols, H = gray.rows;
  // OpenCV's scaling of the derivatives (cornerEigenValsVecs: 2^(aperture-1)
  // * block size * 255 for 8-bit input), so the response is cv::cornerMinEigenVal's.
  const float scale = 1.0f / (4.0f * 3.0f * 255.0f);
  // Per row: the row padded by one pixel on each side (reflect-101), the
  // derivatives and products, and their 3-tap row sums; the row sums of all
  // rows are kept for the vertical pass. The inner loops have no branches,
  // so the compiler vectorises them.
  thread_local std::vector<float> hxx, hxy, hyy, pxx, pxy, pyy;
  thread_local std::vector<int16_t> p0, p1, p2;
  const size_t n = static_cast<size_t>(W) * H;
  hxx.resize(n);
  hxy.resize(n);
  hyy.resize(n);
  pxx.resize(W + 2);
  pxy.resize(W + 2);
  pyy.resize(W + 2);
  p0.resize(W + 2);
  p1.resize(W + 2);
  p2.resize(W + 2);
  const auto pad = [&](int y, std::vector<int16_t>& row) {
    const uint8_t* r = gray.ptr<uint8_t>(reflect101(y, H));
    for (int x = 0; x < W; ++x) row[x + 1] = r[x];
    row[0] = r[1];
    row[W + 1] = r[W - 2];
  };
  int64_t lap_sum = 0;
  // Rows y - 1, y, y + 1 in p0, p1, p2: each row is padded once, then the
  // buffers move up a row.
  pad(-1, p0);
  pad(0, p1);
  for (int y = 0; y < H; ++y) {
    pad(y + 1, p2);
    const int16_t* a = p0.data() + 1;
    const int16_t* c = p1.data() + 1;
    const int16_t* e = p2.data() + 1;
    int lap_row = 0;
    for (int x = 0; x < W; ++x) {
      const int gx = (a[x + 1] - a[x - 1]) + 2 * (c[x + 1] - c[x - 1]) + (e[x + 1] - e[x - 1]);
      const int gy = (e[x - 1] + 2 * e[x] + e[x + 1]) - (a[x - 1] + 2 * a[x] + a[x + 1]);
      const float fx = static_cast<float>(gx) * scale, fy = static_cast<float>(gy) * scale;
      pxx[x + 1] = fx * fx;
      pxy[x + 1] = fx * fy;
      pyy[x + 1] = fy * fy;
      const int lap = a[x] + e[x] + c[x - 1] + c[x + 1] - 4 * c[x];
      lap_row += std::abs(lap);
    }
    lap_sum += lap_row;
    // Reflect-101 of the products at the sides (the Sobel at x = -1 is the one at x = 1).
    pxx[0] = pxx[2];
    pxy[0] = pxy[2];
    pyy[0] = pyy[2];
    pxx[W + 1] = pxx[W - 1];
    pxy[W + 1] = pxy[W - 1];
    pyy[W + 1] = pyy[W - 1];
    row_sum3(pxx.data(), hxx.data() + static_cast<size_t>(y) * W, W);
    row_sum3(pxy.data(), hxy.data() + static_cast<size_t>(y) * W, W);
    row_sum3(pyy.data(), hyy.data() + static_cast<size_t>(y) * W, W);
    std::swap(p0, p1);
    std::swap(p1, p2);
  }
  response.create(H, W, CV_32F);
  for (int y = 0; y < H; ++y) {
    const size_t a = static_cast<size_t>(reflect101(y - 1, H)) * W, b = static_cast<size_t>(y) * W,
                 c = static_cast<size_t>(reflect101(y + 1, H)) * W;
    min_eigen_row(hxx.data() + a, hxx.data() + b, hxx.data() + c, hxy.data() + a, hxy.data() + b, hxy.data() + c,
                  hyy.data() + a, hyy.data() + b, hyy.data() + c, response.ptr<float>(y), W);
  }
  double mx = 0;
  cv::minMaxLoc(response, nullptr, &mx);
  *max_response = mx;
  *sharpness = static_cast<double>(lap_sum) / (static_cast<double>(W) * H);
}

CornerImage compute_corner_image(const cv::Mat& image, const MappingOptions& options) {
  if (image.empty()) throw Error("mapping: empty image given to the point sampler");
  cv::Mat gray;
  if (image.type() == CV_8UC3)
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else if (image.type() == CV_8UC1)
    gray = image;
  else
    throw Error("mapping: the point sampler needs a BGR8 or grey 8-bit image");
  CornerImage out;
  out.gray = gray;
  out.scale = options.gftt_downsample;
  cv::Mat small;
  if (out.scale == 2)
    cv::pyrDown(gray, small);
  else
    small = gray;
  if (options.gftt_block_size == 3) {  // the default: one fused pass
    corner_min_eigen_3x3(small, out.response, &out.max_response, &out.sharpness);
    return out;
  }
  cv::cornerMinEigenVal(small, out.response, options.gftt_block_size, 3);
  cv::minMaxLoc(out.response, nullptr, &out.max_response);
  cv::Mat lap;
  cv::Laplacian(small, lap, CV_16S, 1);
  out.sharpness = cv::mean(cv::abs(lap))[0];
  return out;
}

namespace {
// Uniform grid of points for radius queries; radius <= cell size.
class PointGrid {
 public:
  PointGrid(double width, double height, double cell)
      : cell_(std::max(cell, 1.0)),
        nx_(std::max(1, static_cast<int>(std::ceil(width / cell_)) + 2)),
        ny_(std::max(1, static_cast<int>(std::ceil(height / cell_)) + 2)),
        cells_(static_cast<size_t>(nx_) * ny_) {}
  // z: the point's depth (0: blocks at any depth).
  void add(const Eigen::Vector2d& p, double radius, double z = 0.0) {
    const int k = index(p);
    if (k >= 0) cells_[k].push_back({p, radius, z});
  }
  // True when p lies within the radius of a stored point, or within `own` of
  // one, unless p's depth z lies in front of that point by more than
  // `front(point's z)` (a surface in front of another, at a silhouette).
  template <typename Front>
  bool blocked(const Eigen::Vector2d& p, double own, double z, const Front& front) const {
    const int cx = static_cast<int>(std::floor(p.x() / cell_)) + 1;
    const int cy = static_cast<int>(std::floor(p.y() / cell_)) + 1;
    for (int y = cy - 1; y <= cy + 1; ++y)
      for (int x = cx - 1; x <= cx + 1; ++x) {
        if (x < 0 || y < 0 || x >= nx_ || y >= ny_) continue;
        for (const auto& e : cells_[static_cast<size_t>(y) * nx_ + x]) {
          const double r = std::max(e.radius, own);
          if ((e.p - p).squaredNorm() < r * r && !(z > 0 && e.z > 0 && z < e.z - front(e.z))) return true;
        }
      }
    return false;
  }

 private:
  struct Entry {
    Eigen::Vector2d p;
    double radius;
    double z;
  };
  int index(const Eigen::Vector2d& p) const {
    const int x = static_cast<int>(std::floor(p.x() / cell_)) + 1;
    const int y = static_cast<int>(std::floor(p.y() / cell_)) + 1;
    if (x < 0 || y < 0 || x >= nx_ || y >= ny_) return -1;
    return y * nx_ + x;
  }
  double cell_;
  int nx_, ny_;
  std::vector<std::vector<Entry>> cells_;
};

// Whether depth d is a valid depth of the options' range.
bool valid_depth(float d, const MappingOptions& o) {
  return std::isfinite(d) && d >= o.min_depth_m && d <= o.max_depth_m;
}

// Pixels on the near side of the depth edges, one test every kStep pixels:
// a valid depth whose neighbour kStep pixels away (right, left, down, up) is
// farther by more than the depth edge spread (depth_edge_abs_m +
// depth_edge_rel * depth), moved towards that neighbour to the last pixel
// still on the near surface.
std::vector<Eigen::Vector2d> silhouette_pixels(const cv::Mat& depth_m, const MappingOptions& o) {
  constexpr int kStep = 4;
  static const int kDir[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  std::vector<Eigen::Vector2d> out;
  const auto at = [&depth_m](int x, int y) { return depth_m.at<float>(y, x); };
  for (int y = kStep; y < depth_m.rows - kStep; y += kStep)
    for (int x = kStep; x < depth_m.cols - kStep; x += kStep) {
      const float d = at(x, y);
      if (!valid_depth(d, o)) continue;
      const double far = d + o.depth_edge_abs_m + o.depth_edge_rel * d;
      for (const auto& dir : kDir) {
        const float q = at(x + kStep * dir[0], y + kStep * dir[1]);
        if (!valid_depth(q, o) || q <= far) continue;
        int k = 0;
        while (k + 1 < kStep) {
          const float n = at(x + (k + 1) * dir[0], y + (k + 1) * dir[1]);
          if (!valid_depth(n, o) || n > far) break;
          ++k;
        }
        out.emplace_back(x + k * dir[0], y + k * dir[1]);
        break;
      }
    }
  return out;
}
}  // namespace

std::vector<Eigen::Vector2d> select_corners(const CornerImage& corners, const std::vector<Eigen::Vector2d>& occupied_px,
                                            const MappingOptions& options, const std::vector<double>* occupied_z,
                                            const cv::Mat* depth_m) {
  std::vector<Eigen::Vector2d> out;
  const cv::Mat& R = corners.response;
  if (R.empty() || corners.max_response <= 0) return out;
  const int s = corners.scale;
  const double threshold = options.gftt_quality * corners.max_response;
  // One candidate (the strongest) per cell of the minimum distance.
  const double cell_full = options.gftt_min_distance_px;
  const double cell = std::max(1.0, cell_full / s);
  const int ncx = static_cast<int>(std::ceil(R.cols / cell));
  const int ncy = static_cast<int>(std::ceil(R.rows / cell));
  // Below any response: a cell of perfectly flat colour (a printed marker's background) still has a fill candidate.
  std::vector<float> best(static_cast<size_t>(ncx) * ncy, -1.0f);
  std::vector<int> best_at(best.size(), -1);
  const int border = options.gftt_block_size / 2 + 1;
  thread_local std::vector<int> col_cell;  // x / cell, once per column
  col_cell.resize(R.cols);
  for (int x = 0; x < R.cols; ++x) col_cell[x] = static_cast<int>(x / cell);
  for (int y = border; y < R.rows - border; ++y) {
    const float* row = R.ptr<float>(y);
    const int cy = static_cast<int>(y / cell);
    for (int x = border; x < R.cols - border; ++x) {
      const float v = row[x];
      const size_t k = static_cast<size_t>(cy) * ncx + col_cell[x];
      if (v > best[k]) {
        best[k] = v;
        best_at[k] = y * R.cols + x;
      }
    }
  }
  std::vector<std::pair<float, int>> cand, weak;
  cand.reserve(best.size());
  for (size_t k = 0; k < best.size(); ++k) {
    if (best_at[k] < 0) continue;
    (best[k] >= threshold ? cand : weak).emplace_back(best[k], best_at[k]);
  }
  // Strongest first; ties by position so the result is deterministic.
  const auto stronger = [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  };
  std::sort(cand.begin(), cand.end(), stronger);
  std::sort(weak.begin(), weak.end(), stronger);
  const double radius_proj = options.min_dist_to_projected_px;
  const double radius_own = options.gftt_min_distance_px;
  const double radius_fill = options.fill_spacing_px;
  PointGrid grid(R.cols * s, R.rows * s, std::max({radius_proj, radius_own, radius_fill}));
  const bool by_depth = options.sample_silhouettes && occupied_z && depth_m;
  for (size_t i = 0; i < occupied_px.size(); ++i)
    grid.add(occupied_px[i], radius_proj, by_depth ? (*occupied_z)[i] : 0.0);
  const auto front = [&options](double z) { return options.occlusion_abs_m + options.occlusion_rel * z; };
  // The measured depth at p (0 when none): a window vertex blocks samples on
  // its own surface, not on one in front of it.
  const auto depth_at = [&](const Eigen::Vector2d& p) {
    if (!by_depth) return 0.0;
    const int x = std::clamp(static_cast<int>(std::lround(p.x())), 0, depth_m->cols - 1);
    const int y = std::clamp(static_cast<int>(std::lround(p.y())), 0, depth_m->rows - 1);
    const float d = depth_m->at<float>(y, x);
    return std::isfinite(d) && d > 0 ? static_cast<double>(d) : 0.0;
  };
  for (const auto& [v, at] : cand) {
    if (static_cast<int>(out.size()) >= options.gftt_max_points) break;
    const int x = at % R.cols, y = at / R.cols;
    // Centre of the response pixel in full-resolution pixel coordinates.
    const Eigen::Vector2d p(s * x + 0.5 * (s - 1), s * y + 0.5 * (s - 1));
    if (grid.blocked(p, radius_own, depth_at(p), front)) continue;
    grid.add(p, 0.0);
    out.push_back(p);
  }
  // The near side of the depth edges: a cell's strongest response is seldom
  // on the silhouette, and one that straddles it has no usable depth.
  if (by_depth)
    for (const Eigen::Vector2d& p : silhouette_pixels(*depth_m, options)) {
      if (grid.blocked(p, radius_own, depth_at(p), front)) continue;
      grid.add(p, 0.0);
      out.push_back(p);
    }
  // Fill: textureless surfaces (walls, sand, a white desk) have no corners
  // but still need vertices; the strongest weak pixel of each empty area,
  // fill_spacing_px from everything else.
  if (radius_fill > 0) {
    for (const auto& [v, at] : weak) {
      const int x = at % R.cols, y = at / R.cols;
      const Eigen::Vector2d p(s * x + 0.5 * (s - 1), s * y + 0.5 * (s - 1));
      if (grid.blocked(p, radius_fill, depth_at(p), front)) continue;
      grid.add(p, 0.0);
      out.push_back(p);
    }
  }
  return out;
}

DepthVerdict robust_depth(const cv::Mat& depth_m, const Eigen::Vector2d& px, const MappingOptions& options,
                          double* depth_out) {
  const int r = options.depth_window_radius_px;
  const int cx = static_cast<int>(std::lround(px.x())), cy = static_cast<int>(std::lround(px.y()));
  float vals[121];
  int n = 0, total = 0;
  for (int y = cy - r; y <= cy + r; ++y) {
    if (y < 0 || y >= depth_m.rows) {
      total += 2 * r + 1;
      continue;
    }
    const float* row = depth_m.ptr<float>(y);
    for (int x = cx - r; x <= cx + r; ++x) {
      ++total;
      if (x < 0 || x >= depth_m.cols) continue;
      const float d = row[x];
      if (std::isfinite(d) && d >= options.min_depth_m && d <= options.max_depth_m) vals[n++] = d;
    }
  }
  if (n == 0 || n < options.depth_min_valid_fraction * total) return DepthVerdict::kInvalid;
  std::nth_element(vals, vals + n / 2, vals + n);
  const double med = vals[n / 2];
  const auto [mn, mx] = std::minmax_element(vals, vals + n);
  if (*mx - *mn > options.depth_edge_abs_m + options.depth_edge_rel * med) return DepthVerdict::kEdge;
  *depth_out = med;
  return DepthVerdict::kOk;
}

DepthVerdict foreground_depth(const cv::Mat& depth_m, Eigen::Vector2d* px, const MappingOptions& options,
                              double* depth_out) {
  const DepthVerdict v = robust_depth(depth_m, *px, options, depth_out);
  if (v != DepthVerdict::kEdge || !options.sample_silhouettes) return v;
  // The nearer surface: the values within the edge spread of the smallest.
  const int r = options.depth_window_radius_px;
  const int cx = static_cast<int>(std::lround(px->x())), cy = static_cast<int>(std::lround(px->y()));
  float vals[121];
  int n = 0;
  double lo = std::numeric_limits<double>::infinity();
  for (int y = std::max(0, cy - r); y <= std::min(depth_m.rows - 1, cy + r); ++y)
    for (int x = std::max(0, cx - r); x <= std::min(depth_m.cols - 1, cx + r); ++x) {
      const float d = depth_m.at<float>(y, x);
      if (valid_depth(d, options)) lo = std::min(lo, static_cast<double>(d));
    }
  const double hi = lo + options.depth_edge_abs_m + options.depth_edge_rel * lo;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (int y = std::max(0, cy - r); y <= std::min(depth_m.rows - 1, cy + r); ++y)
    for (int x = std::max(0, cx - r); x <= std::min(depth_m.cols - 1, cx + r); ++x) {
      const float d = depth_m.at<float>(y, x);
      if (!valid_depth(d, options) || d > hi) continue;
      vals[n++] = d;
      sum += Eigen::Vector2d(x, y);
    }
  constexpr double kMinNearShare = 0.3;  // of the window: a surface, not flying pixels
  const int side = 2 * r + 1;
  if (n < kMinNearShare * side * side) return DepthVerdict::kEdge;
  std::nth_element(vals, vals + n / 2, vals + n);
  *depth_out = vals[n / 2];
  *px = sum / n;
  return DepthVerdict::kOk;
}

}  // namespace seamesh
