#include "seamesh/tracking/orb_extractor.h"

#include <algorithm>
#include <cmath>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"

namespace seamesh::tracking {
namespace {
constexpr int kHalfPatch = 15;   // orientation patch radius (31 px patch, as rBRIEF)
constexpr int kEdge = 19;        // keypoints keep this far from a level's border
}  // namespace

ScalePyramid ScalePyramid::make(int n_levels, double scale_factor) {
  ScalePyramid p;
  p.scale.resize(n_levels);
  p.inv_sigma2.resize(n_levels);
  for (int l = 0; l < n_levels; ++l) {
    p.scale[l] = std::pow(scale_factor, l);
    p.inv_sigma2[l] = 1.0 / (p.scale[l] * p.scale[l]);
  }
  p.log_scale_factor = std::log(scale_factor);
  return p;
}

OrbExtractor::OrbExtractor(const OrbOptions& options) : options_(options) {
  options_.check();
  pyramid_ = ScalePyramid::make(options_.n_levels, options_.scale_factor);
  // Features per level proportional to the level's area^(1/2) (a geometric
  // series), so every level contributes in proportion to its size.
  const double f = 1.0 / options_.scale_factor;
  double n = options_.n_features * (1 - f) / (1 - std::pow(f, options_.n_levels));
  int total = 0;
  features_per_level_.resize(options_.n_levels);
  for (int l = 0; l < options_.n_levels - 1; ++l) {
    features_per_level_[l] = static_cast<int>(std::lround(n));
    total += features_per_level_[l];
    n *= f;
  }
  features_per_level_.back() = std::max(0, options_.n_features - total);
  umax_.resize(kHalfPatch + 1);
  for (int v = 0; v <= kHalfPatch; ++v)
    umax_[v] = static_cast<int>(std::floor(std::sqrt(double(kHalfPatch * kHalfPatch) - v * v) + 1e-9));
}

std::vector<std::vector<cv::KeyPoint>> OrbExtractor::detect_cells(const cv::Mat& level_img) const {
  const int W = level_img.cols, H = level_img.rows;
  // FAST at ini_th_fast over the level; cells left without a corner are
  // searched again at min_th_fast (ORB-SLAM's low-contrast fallback).
  const int cx = std::max(1, (W - 2 * kEdge) / options_.cell_px);
  const int cy = std::max(1, (H - 2 * kEdge) / options_.cell_px);
  const double cw = double(W - 2 * kEdge) / cx, ch = double(H - 2 * kEdge) / cy;
  std::vector<std::vector<cv::KeyPoint>> cells(cx * cy);
  auto bin = [&](std::vector<cv::KeyPoint>& found, int ox, int oy, int only_cell) {
    for (auto& kp : found) {
      kp.pt.x += ox;
      kp.pt.y += oy;
      if (kp.pt.x < kEdge || kp.pt.y < kEdge || kp.pt.x >= W - kEdge || kp.pt.y >= H - kEdge) continue;
      const int ix = std::min(cx - 1, static_cast<int>((kp.pt.x - kEdge) / cw));
      const int iy = std::min(cy - 1, static_cast<int>((kp.pt.y - kEdge) / ch));
      if (only_cell >= 0 && iy * cx + ix != only_cell) continue;
      cells[iy * cx + ix].push_back(kp);
    }
  };
  {
    std::vector<cv::KeyPoint> all;
    cv::Mat roi = level_img(cv::Rect(kEdge - 3, kEdge - 3, W - 2 * kEdge + 6, H - 2 * kEdge + 6));
    cv::FAST(roi, all, options_.ini_th_fast, true, cv::FastFeatureDetector::TYPE_9_16);
    bin(all, kEdge - 3, kEdge - 3, -1);
  }
  for (int iy = 0; iy < cy; ++iy)
    for (int ix = 0; ix < cx; ++ix) {
      const int c = iy * cx + ix;
      if (!cells[c].empty()) continue;
      // The cell plus the 3-pixel margin FAST needs, clipped to the level.
      const int x0 = std::max(0, static_cast<int>(kEdge + ix * cw) - 3);
      const int y0 = std::max(0, static_cast<int>(kEdge + iy * ch) - 3);
      const int x1 = std::min(W, static_cast<int>(kEdge + (ix + 1) * cw) + 4);
      const int y1 = std::min(H, static_cast<int>(kEdge + (iy + 1) * ch) + 4);
      if (x1 - x0 < 7 || y1 - y0 < 7) continue;
      std::vector<cv::KeyPoint> low;
      cv::FAST(level_img(cv::Rect(x0, y0, x1 - x0, y1 - y0)), low, options_.min_th_fast, true,
               cv::FastFeatureDetector::TYPE_9_16);
      bin(low, x0, y0, c);
    }
  return cells;
}

namespace {
// Round-robin over cells by rank: every cell gives its best corner before
// any gives its second; the last, partial round goes to the strongest.
std::vector<cv::KeyPoint> spread_over_cells(std::vector<std::vector<cv::KeyPoint>>& cells, size_t want) {
  auto stronger = [](const cv::KeyPoint& a, const cv::KeyPoint& b) { return a.response > b.response; };
  size_t available = 0;
  for (auto& c : cells) {
    std::sort(c.begin(), c.end(), stronger);
    available += c.size();
  }
  want = std::min(want, available);
  std::vector<cv::KeyPoint> kps;
  kps.reserve(want);
  for (size_t rank = 0; kps.size() < want; ++rank) {
    std::vector<cv::KeyPoint> round;
    for (auto& c : cells)
      if (c.size() > rank) round.push_back(c[rank]);
    if (round.empty()) break;
    if (kps.size() + round.size() > want) {
      std::sort(round.begin(), round.end(), stronger);
      round.resize(want - kps.size());
    }
    kps.insert(kps.end(), round.begin(), round.end());
  }
  return kps;
}
}  // namespace

void OrbExtractor::orient(const cv::Mat& level_img, std::vector<cv::KeyPoint>& kps) const {
  // Intensity-centroid orientation on the unblurred level.
  const int step = static_cast<int>(level_img.step1());
  for (auto& kp : kps) {
    const uchar* center = level_img.ptr<uchar>(cvRound(kp.pt.y)) + cvRound(kp.pt.x);
    // Integer sums (at most 15 * 255 * 721 in magnitude): exact, as the
    // double sums they replace were, and cheaper.
    int m01 = 0, m10 = 0;
    for (int u = -kHalfPatch; u <= kHalfPatch; ++u) m10 += u * center[u];
    for (int v = 1; v <= kHalfPatch; ++v) {
      int vsum = 0;
      const int d = umax_[v];
      const uchar* up = center + v * step;
      const uchar* dn = center - v * step;
      for (int u = -d; u <= d; ++u) {
        vsum += up[u] - dn[u];
        m10 += u * (up[u] + dn[u]);
      }
      m01 += v * vsum;
    }
    float a = static_cast<float>(std::atan2(double(m01), double(m10)) * 180.0 / CV_PI);
    if (a < 0) a += 360.f;
    kp.angle = a;
    kp.octave = 0;  // cv::ORB works on this level alone
    kp.size = static_cast<float>(31.0);
  }
}

void OrbExtractor::extract_level(const cv::Mat& level_img, int level, std::vector<cv::KeyPoint>& level_kps,
                                 cv::Mat& desc) const {
  std::vector<std::vector<cv::KeyPoint>> cells = detect_cells(level_img);
  level_kps = spread_over_cells(cells, features_per_level_[level]);
  orient(level_img, level_kps);
  if (!level_kps.empty()) {
    static thread_local cv::Ptr<cv::ORB> orb;
    if (!orb) orb = cv::ORB::create(500, 1.2f, 1, kEdge, 0, 2, cv::ORB::HARRIS_SCORE, 31, 20);
    orb->compute(level_img, level_kps, desc);
    SEAMESH_CHECK(level_kps.size() == static_cast<size_t>(desc.rows), "ORB descriptor count");
  }
  const float s = static_cast<float>(pyramid_.scale[level]);
  for (auto& kp : level_kps) {
    kp.pt *= s;
    kp.octave = level;
    kp.size *= s;
  }
}

void OrbExtractor::extract(const cv::Mat& gray, std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) const {
  SEAMESH_CHECK(gray.type() == CV_8UC1, "ORB needs an 8-bit grey image");
  keypoints.clear();
  descriptors.release();
  // The pyramid first (each level resized from the one above), then each
  // level's corners and descriptors. (Extracting the levels on two threads
  // gave the same features but no shorter tracking in real-time mode, where
  // the other core is busy with the next frame's enhancement and the mesh:
  // docs/results.md.)
  std::vector<cv::Mat> levels{gray};
  for (int l = 1; l < options_.n_levels; ++l) {
    const cv::Size sz(static_cast<int>(std::lround(gray.cols / pyramid_.scale[l])),
                      static_cast<int>(std::lround(gray.rows / pyramid_.scale[l])));
    if (sz.width < 2 * kEdge + 8 || sz.height < 2 * kEdge + 8) break;
    cv::Mat next;
    cv::resize(levels.back(), next, sz, 0, 0, cv::INTER_LINEAR);
    levels.push_back(next);
  }
  if (gray.cols < 2 * kEdge + 8 || gray.rows < 2 * kEdge + 8) levels.clear();
  const int n = static_cast<int>(levels.size());
  std::vector<std::vector<cv::KeyPoint>> kps(n);
  std::vector<cv::Mat> descs(n);
  for (int l = 0; l < n; ++l) extract_level(levels[l], l, kps[l], descs[l]);
  for (int l = 0; l < n; ++l) keypoints.insert(keypoints.end(), kps[l].begin(), kps[l].end());
  std::vector<cv::Mat> nonempty;
  for (const cv::Mat& d : descs)
    if (!d.empty()) nonempty.push_back(d);
  if (!nonempty.empty()) cv::vconcat(nonempty, descriptors);
  else descriptors = cv::Mat(0, 32, CV_8U);
}

double grid_coverage(const std::vector<cv::KeyPoint>& keypoints, cv::Size image, int cells_x, int cells_y) {
  std::vector<char> occ(cells_x * cells_y, 0);
  for (const auto& k : keypoints) {
    const int ix = std::clamp(static_cast<int>(k.pt.x * cells_x / image.width), 0, cells_x - 1);
    const int iy = std::clamp(static_cast<int>(k.pt.y * cells_y / image.height), 0, cells_y - 1);
    occ[iy * cells_x + ix] = 1;
  }
  return std::count(occ.begin(), occ.end(), 1) / double(occ.size());
}

}  // namespace seamesh::tracking
