#include "seamesh/mapping/texture_atlas.h"

#include <algorithm>
#include <cmath>

#include "seamesh/core/error.h"

namespace seamesh {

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
  const double fx = cam.fx(), fy = cam.fy(), cx = cam.cx(), cy = cam.cy();
  const int W = raw.cols, H = raw.rows;
  for (int j = 0; j < rect.h; ++j) {
    cv::Vec3b* out = dst.ptr<cv::Vec3b>(j);
    const double uy = rect.y0 + j / density;
    for (int i = 0; i < rect.w; ++i) {
      const double ux = rect.x0 + i / density;
      double sx = ux, sy = uy;
      if (distorted) {
        const Eigen::Vector2d d = cam.distort_normalized({(ux - cx) / fx, (uy - cy) / fy});
        sx = fx * d.x() + cx;
        sy = fy * d.y() + cy;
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
