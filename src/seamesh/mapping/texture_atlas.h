#pragma once
// Texture patches and their packing into atlas pages.
//
// A triangle's patch is the axis-aligned box around its projection in its
// best view, in UNDISTORTED pixels, plus a margin of real image context
// (so bilinear filtering and mip-maps at the patch edge read image content
// and not a neighbouring patch: no seams bleed). Texels are resampled from
// the raw (distorted) image through the camera's distortion, so the texture
// is consistent with the ideal-pinhole geometry of the mesh.
#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>
#include <vector>

#include "seamesh/core/camera.h"

namespace seamesh {

// Texel (i, j) of the patch shows the undistorted image point
// (x0 + i / density, y0 + j / density).
struct PatchRect {
  double x0 = 0, y0 = 0;
  int w = 0, h = 0;
};

// The patch box of a triangle with undistorted pixels px, `margin` texels of
// context on every side.
PatchRect patch_rect(const std::array<Eigen::Vector2d, 3>& px_undist, double texel_density, int margin);

// Fills `dst` (CV_8UC3, rect.h x rect.w, may be a view into an atlas page)
// by bilinear sampling of `raw_bgr` at the distorted position of every texel
// (clamped to the image border). Throws seamesh::Error on a size mismatch.
void sample_patch(const cv::Mat& raw_bgr, const PinholeCamera& camera, const PatchRect& rect, double texel_density,
                  cv::Mat dst);

// One view of a triangle for a blended patch: its image, where the
// triangle's vertices lie in it (undistorted pixels, in the same order as
// the patch's reference vertices), its weight (> 0) and a colour scale
// applied to its samples (exposure compensation; 1 = as is).
struct PatchView {
  const cv::Mat* raw_bgr = nullptr;
  std::array<Eigen::Vector2d, 3> px_undist;
  double weight = 1.0;
  double gain = 1.0;
};

// Multi-view texture fusion of one patch. `rect` is laid out on a reference
// view in which the triangle's vertices are at `ref_px_undist`; a texel is
// carried into each view by the affine map that takes the reference
// vertices onto that view's (exact at the vertices; inside the small
// triangles of the mesh the perspective term is a fraction of a pixel) and
// bilinearly sampled through the camera's distortion. A view contributes
// only where the texel lands inside its image. Only texels within `band`
// texels of the triangle are blended (what bilinear filtering and the first
// mip levels read; the patch margin, MappingOptions::texture_margin_px).
//
// prior_weight = 0: `dst` is overwritten with the weighted mean of the
// views; a texel not blended (outside the band, or seen by no view) takes
// views[0]'s sample, clamped to its image as sample_patch (the nearest
// pixel outside the band, where only coarse mip levels read). prior_weight > 0: `dst` holds
// the mean of earlier views of total weight prior_weight, and each texel
// becomes the running weighted mean (prior_weight * dst + sum w c) /
// (prior_weight + sum w), as colour fusion in a TSDF. Views that agree
// leave the texel as any one of them gives it; views with independent noise
// give their weighted mean, the least-squares colour of the surface point.
// Throws seamesh::Error on a size or type mismatch, a negative band, or
// when views is empty.
void blend_patch(const std::vector<PatchView>& views, const std::array<Eigen::Vector2d, 3>& ref_px_undist,
                 double prior_weight, int band, const PinholeCamera& camera, const PatchRect& rect, double texel_density,
                 cv::Mat dst);

// The texel kernel of blend_patch: n texels of one patch row, texel i
// sampled at (xs[i], ys[i]) in `img` (CV_8UC3, at least 2x2).
// kFresh: the source is clamped to the image and out[i] = b * sample, with
// bilinear interpolation in fixed point (7 bits of sub-pixel position);
// kFreshNearest: the same with the nearest pixel (texels outside the
// triangle's band, which only coarse mip levels read).
// kBlend: only texels whose source lies inside the image change, to
// a * out[i] + b * sample (a running mean), bilinear.
// All round to the nearest grey level and saturate to [0, 255]. Integer
// weights: cheaper than float interpolation, which converts twelve bytes a
// texel.
enum class BakeMode { kFresh, kFreshNearest, kBlend };
void bake_row(const cv::Mat& img, const float* xs, const float* ys, int n, BakeMode mode, float a, float b,
              cv::Vec3b* out);

// Fills every texel of `page` (CV_8UC3) outside the `patches` rectangles
// (clipped to the page) by pull-push: the patches' mean colours over blocks
// of 4 texels (a 512 x 512 grid on larger pages), then over ever coarser
// blocks, drawn back bilinearly into the empty space. Texels inside a patch
// are left as they are. An atlas page is mostly gutters, dead patches (faces
// re-textured elsewhere) and empty rows; filled, they cost JPEG few bytes,
// and the mip levels of a patch border blend it with colours like its own,
// not black. With no patch the page is left unchanged.
void fill_gutters(cv::Mat& page, const std::vector<cv::Rect>& patches);

// Shelf packer of rectangles into square pages. Deterministic; a rectangle
// larger than a page is a caller error (MappingOptions::check prevents it).
class AtlasPacker {
 public:
  struct Slot {
    int page = -1;
    int x = 0, y = 0;
  };
  explicit AtlasPacker(int page_px = 2048);
  // Reserves a w x h rectangle (1 texel of gap is kept around it).
  Slot allocate(int w, int h);
  int page_px() const { return page_px_; }
  int num_pages() const { return pages_; }
  // Texels reserved so far (for statistics).
  size_t used_texels() const { return used_; }

 private:
  int page_px_;
  int pages_ = 0;
  int shelf_y_ = 0, shelf_h_ = 0, cursor_x_ = 0;
  size_t used_ = 0;
};

// UV (in [0,1], v down, texel centres at (i + 0.5) / page_px as glTF) of the
// undistorted point px of a patch placed at `slot`.
Eigen::Vector2f patch_uv(const AtlasPacker::Slot& slot, const PatchRect& rect, double texel_density, int page_px,
                         const Eigen::Vector2d& px_undist);

}  // namespace seamesh
