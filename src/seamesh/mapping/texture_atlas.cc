#include "seamesh/mapping/texture_atlas.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"

namespace seamesh {

namespace {
// Where the undistorted pixel (ux, uy) lies in the raw image of `cam`.
Eigen::Vector2d distorted_px(const PinholeCamera& cam, double ux, double uy) {
  const Eigen::Vector2d d = cam.distort_normalized({(ux - cam.cx()) / cam.fx(), (uy - cam.cy()) / cam.fy()});
  return {cam.fx() * d.x() + cam.cx(), cam.fy() * d.y() + cam.cy()};
}
}  // namespace

PatchRect patch_rect(const std::array<Eigen::Vector2d, 3>& px, double density, int margin) {
  const double minx = std::min({px[0].x(), px[1].x(), px[2].x()});
  const double miny = std::min({px[0].y(), px[1].y(), px[2].y()});
  const double maxx = std::max({px[0].x(), px[1].x(), px[2].x()});
  const double maxy = std::max({px[0].y(), px[1].y(), px[2].y()});
  PatchRect r;
  // Snap the origin to the texel grid of the image so neighbouring patches of
  // one view sample the same image points.
  r.x0 = std::floor(minx * density) / density - margin / density;
  r.y0 = std::floor(miny * density) / density - margin / density;
  r.w = static_cast<int>(std::ceil((maxx - r.x0) * density)) + margin + 1;
  r.h = static_cast<int>(std::ceil((maxy - r.y0) * density)) + margin + 1;
  return r;
}

void sample_patch(const cv::Mat& raw, const PinholeCamera& cam, const PatchRect& rect, double density, cv::Mat dst) {
  if (raw.type() != CV_8UC3 || dst.type() != CV_8UC3 || dst.cols != rect.w || dst.rows != rect.h)
    throw Error("mapping: sample_patch given images of the wrong type or size");
  const bool distorted = cam.has_distortion();
  const int W = raw.cols, H = raw.rows;
  for (int j = 0; j < rect.h; ++j) {
    cv::Vec3b* out = dst.ptr<cv::Vec3b>(j);
    const double uy = rect.y0 + j / density;
    for (int i = 0; i < rect.w; ++i) {
      const double ux = rect.x0 + i / density;
      double sx = ux, sy = uy;
      if (distorted) {
        const Eigen::Vector2d d = distorted_px(cam, ux, uy);
        sx = d.x();
        sy = d.y();
      }
      sx = std::clamp(sx, 0.0, W - 1.0);
      sy = std::clamp(sy, 0.0, H - 1.0);
      const int x0 = std::min(static_cast<int>(sx), W - 2 < 0 ? 0 : W - 2);
      const int y0 = std::min(static_cast<int>(sy), H - 2 < 0 ? 0 : H - 2);
      const int x1 = std::min(x0 + 1, W - 1), y1 = std::min(y0 + 1, H - 1);
      const double ax = sx - x0, ay = sy - y0;
      const cv::Vec3b& p00 = raw.at<cv::Vec3b>(y0, x0);
      const cv::Vec3b& p01 = raw.at<cv::Vec3b>(y0, x1);
      const cv::Vec3b& p10 = raw.at<cv::Vec3b>(y1, x0);
      const cv::Vec3b& p11 = raw.at<cv::Vec3b>(y1, x1);
      for (int c = 0; c < 3; ++c) {
        const double v = (1 - ay) * ((1 - ax) * p00[c] + ax * p01[c]) + ay * ((1 - ax) * p10[c] + ax * p11[c]);
        out[i][c] = static_cast<uint8_t>(std::clamp(v + 0.5, 0.0, 255.0));
      }
    }
  }
}

namespace {
// The affine map (2x3) that takes the points a[k] onto b[k]; false when a is
// degenerate.
bool affine_from_triangles(const std::array<Eigen::Vector2d, 3>& a, const std::array<Eigen::Vector2d, 3>& b,
                           Eigen::Matrix<double, 2, 3>* A) {
  Eigen::Matrix2d S, T;
  S << a[1] - a[0], a[2] - a[0];
  T << b[1] - b[0], b[2] - b[0];
  const double det = S.determinant();
  if (!std::isfinite(det) || std::abs(det) < 1e-9) return false;
  const Eigen::Matrix2d L = T * S.inverse();
  A->leftCols<2>() = L;
  A->col(2) = b[0] - L * a[0];
  return true;
}

// Where the texels of a patch lie in one view's raw image: exact on a grid
// of kStep texels, bilinear in between (the distortion is smooth, so the
// interpolated positions are off by a small fraction of a pixel).
class SourceGrid {
 public:
  static constexpr int kStep = 8;
  void build(const Eigen::Matrix<double, 2, 3>& A, const PinholeCamera& cam, const PatchRect& rect, double density) {
    gw_ = (rect.w - 1) / kStep + 2;
    gh_ = (rect.h - 1) / kStep + 2;
    g_.resize(static_cast<size_t>(gw_) * gh_);
    const bool distorted = cam.has_distortion();
    for (int gj = 0; gj < gh_; ++gj)
      for (int gi = 0; gi < gw_; ++gi) {
        const double rx = rect.x0 + gi * kStep / density, ry = rect.y0 + gj * kStep / density;
        double sx = A(0, 0) * rx + A(0, 1) * ry + A(0, 2);
        double sy = A(1, 0) * rx + A(1, 1) * ry + A(1, 2);
        if (distorted) {
          const Eigen::Vector2d d = distorted_px(cam, sx, sy);
          sx = d.x();
          sy = d.y();
        }
        g_[static_cast<size_t>(gj) * gw_ + gi] = {static_cast<float>(sx), static_cast<float>(sy)};
      }
  }
  // Source positions of row j at every grid column (interpolated in y).
  void row(int j, std::vector<Eigen::Vector2f>* out) const {
    const int gj = j / kStep;
    const float by = static_cast<float>(j - gj * kStep) / kStep;
    out->resize(gw_);
    for (int gi = 0; gi < gw_; ++gi)
      (*out)[gi] = (1 - by) * g_[static_cast<size_t>(gj) * gw_ + gi] + by * g_[static_cast<size_t>(gj + 1) * gw_ + gi];
  }

 private:
  int gw_ = 0, gh_ = 0;
  std::vector<Eigen::Vector2f> g_;
};

// Source positions of texels i0..i1 of a row whose grid nodes are `row`
// (SourceGrid::row): linear within each cell of kStep texels.
void row_positions(const std::vector<Eigen::Vector2f>& row, int step, int i0, int i1, float* xs, float* ys) {
  for (int i = i0; i <= i1;) {
    const int gi = i / step;
    const int end = std::min(i1, gi * step + step - 1);
    const float ax = row[gi].x(), ay = row[gi].y();
    const float dx = (row[gi + 1].x() - ax) / step, dy = (row[gi + 1].y() - ay) / step;
    for (int b = i - gi * step; i <= end; ++i, ++b) {
      xs[i - i0] = ax + b * dx;
      ys[i - i0] = ay + b * dy;
    }
  }
}

constexpr int kSubBits = 7;  // sub-pixel bits of the bake kernel
constexpr int kSub = 1 << kSubBits;
// 2^-14: the kernel's samples are in units of 1 / kSub^2 grey levels.
constexpr float kFixedToUnit = 1.0f / (kSub * kSub);

// Integer position and weights of a source point inside [0, W-1] x [0, H-1].
struct Tap {
  int x0, y0, wx, wy;  // the top-left pixel; weights of the right / lower pixels, in [0, kSub]
};
inline Tap tap(const cv::Mat& img, float sx, float sy) {
  const int ix = static_cast<int>(sx * kSub + 0.5f), iy = static_cast<int>(sy * kSub + 0.5f);  // nearest 1/kSub
  Tap t{ix >> kSubBits, iy >> kSubBits, ix & (kSub - 1), iy & (kSub - 1)};
  if (t.x0 > img.cols - 2) {  // on the last column: the right pixel, weighted fully
    t.x0 = img.cols - 2;
    t.wx = kSub;
  }
  if (t.y0 > img.rows - 2) {
    t.y0 = img.rows - 2;
    t.wy = kSub;
  }
  return t;
}

// Rounds a texel value to the nearest grey level in [0, 255].
inline uint8_t to_u8(float v) {
  v += 0.5f;
  return static_cast<uint8_t>(v <= 0.0f ? 0.0f : (v >= 255.0f ? 255.0f : v));
}

// Bilinear sample at a tap, in units of 1 / kSub^2 grey levels.
inline void sample(const cv::Mat& img, const Tap& t, int out[3]) {
  const uint8_t* r0 = img.ptr<uint8_t>(t.y0) + 3 * t.x0;
  const uint8_t* r1 = r0 + img.step[0];
  for (int c = 0; c < 3; ++c) {
    const int left = r0[c] * (kSub - t.wy) + r1[c] * t.wy;
    const int right = r0[3 + c] * (kSub - t.wy) + r1[3 + c] * t.wy;
    out[c] = left * (kSub - t.wx) + right * t.wx;
  }
}

inline void bake_texel(const cv::Mat& img, const Tap& t, bool fresh, float a, float bs, cv::Vec3b& out) {
  int v[3];
  sample(img, t, v);
  for (int c = 0; c < 3; ++c) {
    const float s = static_cast<float>(v[c]) * bs;
    out[c] = to_u8(fresh ? s : a * static_cast<float>(out[c]) + s);
  }
}
}  // namespace

void bake_row(const cv::Mat& img, const float* xs, const float* ys, int n, BakeMode mode, float a, float b,
              cv::Vec3b* out) {
  const float W1 = img.cols - 1.0f, H1 = img.rows - 1.0f;
  if (mode == BakeMode::kFreshNearest) {
    for (int i = 0; i < n; ++i) {
      const float sx = !(xs[i] >= 0.0f) ? 0.0f : (xs[i] > W1 ? W1 : xs[i]);
      const float sy = !(ys[i] >= 0.0f) ? 0.0f : (ys[i] > H1 ? H1 : ys[i]);
      const uint8_t* p = img.ptr<uint8_t>(static_cast<int>(sy + 0.5f)) + 3 * static_cast<int>(sx + 0.5f);
      for (int c = 0; c < 3; ++c) out[i][c] = to_u8(b * p[c]);
    }
    return;
  }
  const bool fresh = mode == BakeMode::kFresh;
  const float bs = b * kFixedToUnit;
  for (int i = 0; i < n; ++i) {
    float sx = xs[i], sy = ys[i];
    if (fresh) {
      sx = !(sx >= 0.0f) ? 0.0f : (sx > W1 ? W1 : sx);  // NaN too: clamped, never cast
      sy = !(sy >= 0.0f) ? 0.0f : (sy > H1 ? H1 : sy);
    } else if (!(sx >= 0.0f && sy >= 0.0f && sx <= W1 && sy <= H1)) {
      continue;
    }
    bake_texel(img, tap(img, sx, sy), fresh, a, bs, out[i]);
  }
}

void blend_patch(const std::vector<PatchView>& views, const std::array<Eigen::Vector2d, 3>& ref_px,
                 double prior_weight, int band, const PinholeCamera& cam, const PatchRect& rect, double density,
                 cv::Mat dst) {
  if (views.empty() || dst.type() != CV_8UC3 || dst.cols != rect.w || dst.rows != rect.h || !(prior_weight >= 0) ||
      band < 0)
    throw Error("mapping: blend_patch given no view, a bad prior weight or band, or a patch of the wrong type or size");
  for (const PatchView& v : views)
    if (!v.raw_bgr || v.raw_bgr->type() != CV_8UC3 || v.raw_bgr->cols < 2 || v.raw_bgr->rows < 2)
      throw Error("mapping: blend_patch given a view image of the wrong type or size");
  const size_t n = static_cast<size_t>(rect.w) * rect.h;
  // Scratch reused across calls (a mapper bakes thousands of patches a second).
  thread_local std::vector<int> lo, hi;
  thread_local std::vector<float> acc, wsum;
  thread_local std::vector<Eigen::Vector2f> row;
  thread_local std::vector<float> xs, ys;
  thread_local SourceGrid grid0, grid;
  lo.assign(rect.h, 0);
  hi.assign(rect.h, -1);
  // Texel spans of the rows: the triangle (texel coordinates of ref_px)
  // grown by `band` texels; the rest of the box is never blended.
  {
    std::array<Eigen::Vector2d, 3> t;
    for (int k = 0; k < 3; ++k) t[k] = {(ref_px[k].x() - rect.x0) * density, (ref_px[k].y() - rect.y0) * density};
    const double orient = (t[1] - t[0]).x() * (t[2] - t[0]).y() - (t[1] - t[0]).y() * (t[2] - t[0]).x();
    for (int j = 0; j < rect.h; ++j) {
      double xa = 0, xb = rect.w - 1;
      bool empty = false;
      for (int k = 0; k < 3 && !empty; ++k) {
        const Eigen::Vector2d a = t[k], b = t[(k + 1) % 3];
        // Inward normal of edge a-b: n . (p - a) >= -band inside the grown triangle.
        Eigen::Vector2d nrm(-(b - a).y(), (b - a).x());
        if (orient < 0) nrm = -nrm;
        const double len = nrm.norm();
        if (len < 1e-12) continue;
        nrm /= len;
        const double c = -band - nrm.dot(Eigen::Vector2d(0, j) - a);  // need nrm.x * x >= c
        if (std::abs(nrm.x()) < 1e-12) {
          if (c > 0) empty = true;
        } else if (nrm.x() > 0) {
          xa = std::max(xa, c / nrm.x());
        } else {
          xb = std::min(xb, c / nrm.x());
        }
      }
      if (empty || xa > xb) continue;
      lo[j] = std::max(0, static_cast<int>(std::ceil(xa)));
      hi[j] = std::min(rect.w - 1, static_cast<int>(std::floor(xb)));
    }
  }
  if (views.size() == 1) {
    // One view (how the mapper blends: each view as its image leaves the
    // store): the running mean texel by texel, no accumulators.
    const PatchView& v = views[0];
    if (prior_weight > 0 && !(v.weight > 0)) return;
    Eigen::Matrix<double, 2, 3> A;
    if (!affine_from_triangles(ref_px, v.px_undist, &A)) {
      if (prior_weight == 0) sample_patch(*v.raw_bgr, cam, rect, density, dst);
      return;
    }
    grid0.build(A, cam, rect, density);
    const cv::Mat& img = *v.raw_bgr;
    const bool fresh = prior_weight == 0;
    // New texel = a * old + b * sample (a = 0 for a fresh patch).
    const float a = fresh ? 0.0f : static_cast<float>(prior_weight / (prior_weight + v.weight));
    const float b = static_cast<float>(v.gain) * (fresh ? 1.0f : 1.0f - a);
    xs.resize(rect.w);
    ys.resize(rect.w);
    for (int j = 0; j < rect.h; ++j) {
      if (!fresh && hi[j] < lo[j]) continue;
      grid0.row(j, &row);
      cv::Vec3b* out = dst.ptr<cv::Vec3b>(j);
      if (!fresh) {
        row_positions(row, SourceGrid::kStep, lo[j], hi[j], xs.data(), ys.data());
        bake_row(img, xs.data(), ys.data(), hi[j] - lo[j] + 1, BakeMode::kBlend, a, b, out + lo[j]);
        continue;
      }
      // The whole box: bilinear within the band, the nearest pixel beyond.
      row_positions(row, SourceGrid::kStep, 0, rect.w - 1, xs.data(), ys.data());
      const int b0 = std::min(lo[j], rect.w), b1 = std::max(hi[j] + 1, b0);  // the band, [b0, b1)
      bake_row(img, xs.data(), ys.data(), b0, BakeMode::kFreshNearest, 0, b, out);
      bake_row(img, xs.data() + b0, ys.data() + b0, b1 - b0, BakeMode::kFresh, 0, b, out + b0);
      bake_row(img, xs.data() + b1, ys.data() + b1, rect.w - b1, BakeMode::kFreshNearest, 0, b, out + b1);
    }
    return;
  }
  acc.assign(n * 3, 0.0f);
  wsum.assign(n, 0.0f);
  xs.resize(rect.w);
  ys.resize(rect.w);
  bool have0 = false;  // grid0: views[0], the fallback of a fresh patch
  for (size_t vi = 0; vi < views.size(); ++vi) {
    const PatchView& v = views[vi];
    Eigen::Matrix<double, 2, 3> A;
    if (!affine_from_triangles(ref_px, v.px_undist, &A)) continue;
    SourceGrid& g = vi == 0 ? grid0 : grid;
    g.build(A, cam, rect, density);
    have0 = have0 || vi == 0;
    if (!(v.weight > 0)) continue;
    const cv::Mat& img = *v.raw_bgr;
    const float W1 = img.cols - 1.0f, H1 = img.rows - 1.0f;
    const float w = static_cast<float>(v.weight), wg = static_cast<float>(v.weight * v.gain) * kFixedToUnit;
    for (int j = 0; j < rect.h; ++j) {
      if (hi[j] < lo[j]) continue;
      g.row(j, &row);
      row_positions(row, SourceGrid::kStep, lo[j], hi[j], xs.data(), ys.data());
      for (int i = lo[j]; i <= hi[j]; ++i) {
        const float sx = xs[i - lo[j]], sy = ys[i - lo[j]];
        if (!(sx >= 0 && sy >= 0 && sx <= W1 && sy <= H1)) continue;
        int c[3];
        sample(img, tap(img, sx, sy), c);
        const size_t t = static_cast<size_t>(j) * rect.w + i;
        for (int k = 0; k < 3; ++k) acc[3 * t + k] += wg * static_cast<float>(c[k]);
        wsum[t] += w;
      }
    }
  }
  const float prior = static_cast<float>(prior_weight);
  const cv::Mat& img0 = *views[0].raw_bgr;
  const float gain0 = static_cast<float>(views[0].gain);
  for (int j = 0; j < rect.h; ++j) {
    cv::Vec3b* out = dst.ptr<cv::Vec3b>(j);
    if (prior == 0 && have0) {
      grid0.row(j, &row);
      row_positions(row, SourceGrid::kStep, 0, rect.w - 1, xs.data(), ys.data());
    }
    for (int i = 0; i < rect.w; ++i) {
      const size_t t = static_cast<size_t>(j) * rect.w + i;
      if (wsum[t] > 0) {
        const float den = prior + wsum[t];
        for (int c = 0; c < 3; ++c)
          out[i][c] = static_cast<uint8_t>(std::clamp((prior * out[i][c] + acc[3 * t + c]) / den + 0.5f, 0.0f, 255.0f));
      } else if (prior == 0) {
        // Not blended (outside the band, or no view sees it): views[0],
        // clamped to its image, as a one-view patch takes it.
        if (have0) {
          const BakeMode m = i < lo[j] || i > hi[j] ? BakeMode::kFreshNearest : BakeMode::kFresh;
          bake_row(img0, &xs[i], &ys[i], 1, m, 0, gain0, &out[i]);
        } else {
          out[i] = cv::Vec3b(0, 0, 0);
        }
      }
    }
  }
}

namespace {
// Pull-push on a grid of premultiplied colours (BGR x weight, weight):
// every cell ends with a colour, its own mean where it has weight, else
// drawn bilinearly from ever coarser averages.
cv::Mat pull_push(const cv::Mat& grid) {
  std::vector<cv::Mat> levels{grid};
  while (levels.back().cols > 1 || levels.back().rows > 1) {
    const cv::Mat& f = levels.back();
    cv::Mat c;
    cv::resize(f, c, cv::Size(std::max(1, f.cols / 2), std::max(1, f.rows / 2)), 0, 0, cv::INTER_AREA);
    levels.push_back(c);
  }
  // A cell keeps its own mean in proportion to its weight (up to 1) and
  // takes the coarser level's colour for the rest; the coarsest has its own.
  auto mix = [](const cv::Vec4f& v, const cv::Vec3f& coarser) {
    const float w = v[3];
    if (w <= 1e-12f) return coarser;
    const float k = std::min(1.0f, w);
    return cv::Vec3f(v[0] / w, v[1] / w, v[2] / w) * k + coarser * (1.0f - k);
  };
  cv::Mat cur(levels.back().size(), CV_32FC3);
  for (int y = 0; y < cur.rows; ++y)
    for (int x = 0; x < cur.cols; ++x) {
      const cv::Vec4f v = levels.back().at<cv::Vec4f>(y, x);
      cur.at<cv::Vec3f>(y, x) = v[3] > 1e-12f ? cv::Vec3f(v[0] / v[3], v[1] / v[3], v[2] / v[3]) : cv::Vec3f(0, 0, 0);
    }
  for (int l = static_cast<int>(levels.size()) - 2; l >= 0; --l) {
    const cv::Mat& f = levels[static_cast<size_t>(l)];
    cv::Mat up;
    cv::resize(cur, up, f.size(), 0, 0, cv::INTER_LINEAR);
    cv::Mat next(f.size(), CV_32FC3);
    for (int y = 0; y < f.rows; ++y) {
      const cv::Vec4f* in = f.ptr<cv::Vec4f>(y);
      const cv::Vec3f* u = up.ptr<cv::Vec3f>(y);
      cv::Vec3f* out = next.ptr<cv::Vec3f>(y);
      for (int x = 0; x < f.cols; ++x) out[x] = mix(in[x], u[x]);
    }
    cur = next;
  }
  return cur;
}
}  // namespace

void fill_gutters(cv::Mat& page, const std::vector<cv::Rect>& patches) {
  if (page.type() != CV_8UC3) throw Error("mapping: fill_gutters wants a BGR8 page");
  if (page.empty()) return;
  const cv::Rect whole(0, 0, page.cols, page.rows);
  bool any = false;
  cv::Mat state(page.size(), CV_8U, cv::Scalar(0));  // 1: a patch texel, 0: to fill
  for (const cv::Rect& r : patches) {
    const cv::Rect c = r & whole;
    if (c.area() == 0) continue;
    state(c).setTo(1);
    any = true;
  }
  if (!any) return;
  // Pull-push on blocks of `block` texels (their mean colours), drawn back
  // bilinearly: smooth, so JPEG spends little on it (repeating the border
  // texels outwards instead costs more bytes than black). Blocks of 4
  // texels, larger on pages over 2048 so that the grid stays 512 x 512.
  const int block = std::max(4, (std::max(page.cols, page.rows) + 511) / 512);
  const int gw = (page.cols + block - 1) / block, gh = (page.rows + block - 1) / block;
  cv::Mat grid(gh, gw, CV_32FC4, cv::Scalar::all(0));
  for (int y = 0; y < page.rows; ++y) {
    const uint8_t* st = state.ptr<uint8_t>(y);
    const cv::Vec3b* row = page.ptr<cv::Vec3b>(y);
    cv::Vec4f* cell = grid.ptr<cv::Vec4f>(y / block);
    for (int x = 0; x < page.cols; ++x)
      if (st[x] != 0) cell[x / block] += cv::Vec4f(row[x][0], row[x][1], row[x][2], 1.0f);
  }
  grid /= static_cast<double>(block * block);  // weight: the block's known share
  const cv::Mat fill = pull_push(grid);
  for (int y = 0; y < page.rows; ++y) {
    const uint8_t* st = state.ptr<uint8_t>(y);
    cv::Vec3b* row = page.ptr<cv::Vec3b>(y);
    const float gy = std::clamp((y + 0.5f) / block - 0.5f, 0.0f, gh - 1.0f);
    const int y0 = std::min(static_cast<int>(gy), gh - 1), y1 = std::min(y0 + 1, gh - 1);
    const float by = gy - y0;
    const cv::Vec3f* r0 = fill.ptr<cv::Vec3f>(y0);
    const cv::Vec3f* r1 = fill.ptr<cv::Vec3f>(y1);
    for (int x = 0; x < page.cols; ++x) {
      if (st[x] != 0) continue;
      const float gx = std::clamp((x + 0.5f) / block - 0.5f, 0.0f, gw - 1.0f);
      const int x0 = std::min(static_cast<int>(gx), gw - 1), x1 = std::min(x0 + 1, gw - 1);
      const float bx = gx - x0;
      const cv::Vec3f v = (r0[x0] * (1 - bx) + r0[x1] * bx) * (1 - by) + (r1[x0] * (1 - bx) + r1[x1] * bx) * by;
      for (int c = 0; c < 3; ++c) row[x][c] = static_cast<uint8_t>(std::clamp(v[c] + 0.5f, 0.0f, 255.0f));
    }
  }
}

AtlasPacker::AtlasPacker(int page_px) : page_px_(page_px) {
  if (page_px < 8) throw Error("mapping: atlas page size must be >= 8 texels");
}

AtlasPacker::Slot AtlasPacker::allocate(int w, int h) {
  SEAMESH_CHECK(w > 0 && h > 0 && w + 1 <= page_px_ && h + 1 <= page_px_, "patch larger than an atlas page");
  if (pages_ == 0) {
    pages_ = 1;
    shelf_y_ = shelf_h_ = cursor_x_ = 0;
  }
  if (cursor_x_ + w + 1 > page_px_) {  // next shelf
    shelf_y_ += shelf_h_;
    shelf_h_ = 0;
    cursor_x_ = 0;
  }
  if (shelf_y_ + h + 1 > page_px_) {  // next page
    ++pages_;
    shelf_y_ = shelf_h_ = cursor_x_ = 0;
  }
  Slot s{pages_ - 1, cursor_x_, shelf_y_};
  cursor_x_ += w + 1;
  shelf_h_ = std::max(shelf_h_, h + 1);
  used_ += static_cast<size_t>(w) * h;
  return s;
}

Eigen::Vector2f patch_uv(const AtlasPacker::Slot& slot, const PatchRect& rect, double density, int page_px,
                         const Eigen::Vector2d& px) {
  const double tx = slot.x + (px.x() - rect.x0) * density + 0.5;
  const double ty = slot.y + (px.y() - rect.y0) * density + 0.5;
  return {static_cast<float>(tx / page_px), static_cast<float>(ty / page_px)};
}

}  // namespace seamesh
