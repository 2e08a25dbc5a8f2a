#include "seamesh/mapping/texture_atlas.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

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
// of kStep texels, bilinear in between (the distortion is smooth: a few
// hundredths of a pixel off at 8 texels, at the corners of a Kinect image).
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
  static Eigen::Vector2f at(const std::vector<Eigen::Vector2f>& row, int i) {
    const int gi = i / kStep;
    const float bx = static_cast<float>(i - gi * kStep) / kStep;
    return (1 - bx) * row[gi] + bx * row[gi + 1];
  }

 private:
  int gw_ = 0, gh_ = 0;
  std::vector<Eigen::Vector2f> g_;
};

// Bilinear sample of a BGR8 image at (sx, sy), inside [0, W-1] x [0, H-1].
inline void bilinear(const cv::Mat& img, float sx, float sy, float out[3]) {
  const int x0 = std::min(static_cast<int>(sx), img.cols - 2), y0 = std::min(static_cast<int>(sy), img.rows - 2);
  const float ax = sx - x0, ay = sy - y0;
  const uint8_t* r0 = img.ptr<uint8_t>(y0) + 3 * x0;
  const uint8_t* r1 = img.ptr<uint8_t>(y0 + 1) + 3 * x0;
  for (int c = 0; c < 3; ++c) {
    const float v0 = r0[c] + ax * (r0[3 + c] - r0[c]);
    const float v1 = r1[c] + ax * (r1[3 + c] - r1[c]);
    out[c] = v0 + ay * (v1 - v0);
  }
}
}  // namespace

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
    const float W1 = img.cols - 1.0f, H1 = img.rows - 1.0f;
    const bool fresh = prior_weight == 0;
    // New texel = a * old + b * sample (a = 0 for a fresh patch).
    const float a = fresh ? 0.0f : static_cast<float>(prior_weight / (prior_weight + v.weight));
    const float b = static_cast<float>(v.gain) * (fresh ? 1.0f : 1.0f - a);
    const float g = static_cast<float>(v.gain);
    for (int j = 0; j < rect.h; ++j) {
      if (!fresh && hi[j] < lo[j]) continue;
      grid0.row(j, &row);
      cv::Vec3b* out = dst.ptr<cv::Vec3b>(j);
      const int i0 = fresh ? 0 : lo[j], i1 = fresh ? rect.w - 1 : hi[j];
      for (int i = i0; i <= i1; ++i) {
        const Eigen::Vector2f s = SourceGrid::at(row, i);
        const bool inside = s.x() >= 0 && s.y() >= 0 && s.x() <= W1 && s.y() <= H1;
        float c[3];
        if (fresh) {  // every texel, clamped to the image as sample_patch
          bilinear(img, std::clamp(s.x(), 0.0f, W1), std::clamp(s.y(), 0.0f, H1), c);
          for (int k = 0; k < 3; ++k) out[i][k] = static_cast<uint8_t>(std::clamp(g * c[k] + 0.5f, 0.0f, 255.0f));
        } else if (inside) {
          bilinear(img, s.x(), s.y(), c);
          for (int k = 0; k < 3; ++k)
            out[i][k] = static_cast<uint8_t>(std::clamp(a * out[i][k] + b * c[k] + 0.5f, 0.0f, 255.0f));
        }
      }
    }
    return;
  }
  acc.assign(n * 3, 0.0f);
  wsum.assign(n, 0.0f);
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
    const float w = static_cast<float>(v.weight), wg = static_cast<float>(v.weight * v.gain);
    for (int j = 0; j < rect.h; ++j) {
      if (hi[j] < lo[j]) continue;
      g.row(j, &row);
      for (int i = lo[j]; i <= hi[j]; ++i) {
        const Eigen::Vector2f s = SourceGrid::at(row, i);
        if (!(s.x() >= 0 && s.y() >= 0 && s.x() <= W1 && s.y() <= H1)) continue;
        float c[3];
        bilinear(img, s.x(), s.y(), c);
        const size_t t = static_cast<size_t>(j) * rect.w + i;
        acc[3 * t] += wg * c[0];
        acc[3 * t + 1] += wg * c[1];
        acc[3 * t + 2] += wg * c[2];
        wsum[t] += w;
      }
    }
  }
  const float prior = static_cast<float>(prior_weight);
  const cv::Mat& img0 = *views[0].raw_bgr;
  const float gain0 = static_cast<float>(views[0].gain);
  for (int j = 0; j < rect.h; ++j) {
    cv::Vec3b* out = dst.ptr<cv::Vec3b>(j);
    if (prior == 0 && have0) grid0.row(j, &row);
    for (int i = 0; i < rect.w; ++i) {
      const size_t t = static_cast<size_t>(j) * rect.w + i;
      if (wsum[t] > 0) {
        const float den = prior + wsum[t];
        for (int c = 0; c < 3; ++c)
          out[i][c] = static_cast<uint8_t>(std::clamp((prior * out[i][c] + acc[3 * t + c]) / den + 0.5f, 0.0f, 255.0f));
      } else if (prior == 0) {
        // Not blended (outside the band, or no view sees it): views[0], clamped to its image.
        float c[3] = {0, 0, 0};
        if (have0) {
          const Eigen::Vector2f s = SourceGrid::at(row, i);
          bilinear(img0, std::clamp(s.x(), 0.0f, img0.cols - 1.0f), std::clamp(s.y(), 0.0f, img0.rows - 1.0f), c);
        }
        for (int k = 0; k < 3; ++k) out[i][k] = static_cast<uint8_t>(std::clamp(gain0 * c[k] + 0.5f, 0.0f, 255.0f));
      }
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
