#include "seamesh/stereo/stereo_depth.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/error.h"
#include "seamesh/stereo/block_subpixel.h"
#include "seamesh/stereo/guided_upsample.h"
#include "seamesh/stereo/subpixel_refine.h"

namespace seamesh {

struct StereoDepth::Impl {
  cv::Ptr<cv::StereoSGBM> sgbm;
  cv::Ptr<cv::CLAHE> clahe;
  std::optional<StereoRectifier> rectifier;
  // Per-frame intermediates, kept so that each frame reuses their memory.
  cv::Mat grey_l, grey_r, eq_l, eq_r, small_l, small_r, d16, disp;
};

namespace {

int sgbm_mode(const std::string& m) {
  if (m == "sgbm") return cv::StereoSGBM::MODE_SGBM;
  if (m == "hh") return cv::StereoSGBM::MODE_HH;
  return cv::StereoSGBM::MODE_SGBM_3WAY;
}

}  // namespace

StereoDepth::StereoDepth(const StereoOptions& o, double bf, std::optional<StereoCalibration> calibration)
    : o_(o), bf_(bf), impl_(std::make_unique<Impl>()) {
  o_.check();
  if (!(bf > 0)) throw SettingsError(fmt::format("key 'Camera.bf' must be above 0 for stereo depth, got {}", bf));
  const int s = o_.downscale, bs = o_.block_size;
  // P1 / P2: the usual smoothness penalties for one grey channel, scaled by the block area.
  impl_->sgbm = cv::StereoSGBM::create(o_.min_disparity / s, o_.num_disparities / s, bs, 8 * bs * bs, 32 * bs * bs,
                                       o_.lr_max_diff_px, 31, o_.uniqueness_pct, 0, 0, sgbm_mode(o_.matcher));
  if (o_.preprocess == "clahe") impl_->clahe = cv::createCLAHE(o_.clahe_clip, cv::Size(8, 8));
  if (calibration) impl_->rectifier.emplace(*calibration);
}

StereoDepth::~StereoDepth() = default;

StereoDepthResult StereoDepth::compute(const cv::Mat& left_in, const cv::Mat& right_in) {
  if (left_in.empty() || left_in.size() != right_in.size() || left_in.type() != right_in.type() ||
      (left_in.type() != CV_8UC3 && left_in.type() != CV_8UC1))
    throw Error(fmt::format("stereo depth: the pair must be two 8-bit images of one size, got {}x{} and {}x{}",
                            left_in.cols, left_in.rows, right_in.cols, right_in.rows));
  StereoDepthResult r;
  // Fresh images for the rectified pair: remap must not write into the caller's.
  cv::Mat left, right;
  if (impl_->rectifier) {
    impl_->rectifier->rectify(left_in, right_in, &left, &right);
  } else {
    left = left_in;
    right = right_in;
  }
  if (left.type() == CV_8UC1) cv::cvtColor(left, r.left_rect, cv::COLOR_GRAY2BGR);
  else r.left_rect = left;
  Impl& m = *impl_;
  cv::Mat gl = left, gr = right;
  if (left.type() == CV_8UC3) {
    cv::cvtColor(left, m.grey_l, cv::COLOR_BGR2GRAY);
    cv::cvtColor(right, m.grey_r, cv::COLOR_BGR2GRAY);
    gl = m.grey_l, gr = m.grey_r;
  }
  const cv::Mat gl_raw = gl, gr_raw = gr;  // the refinements fit the images' own noise, not CLAHE's amplified one
  if (m.clahe) {
    m.clahe->apply(gl, m.eq_l);
    m.clahe->apply(gr, m.eq_r);
    gl = m.eq_l, gr = m.eq_r;
  }
  const int s = o_.downscale;
  cv::Mat ml = gl, mr = gr;
  if (s > 1) {
    if (gl.cols % s || gl.rows % s)
      throw Error(fmt::format("stereo depth: StereoDepth.downscale {} needs an image size divisible by it, got {}x{}",
                              s, gl.cols, gl.rows));
    cv::resize(gl, m.small_l, gl.size() / s, 0, 0, cv::INTER_AREA);
    cv::resize(gr, m.small_r, gr.size() / s, 0, 0, cv::INTER_AREA);
    ml = m.small_l, mr = m.small_r;
  }
  cv::Mat& d16 = m.d16;
  m.sgbm->compute(ml, mr, d16);
  if (o_.speckle_window_px > 0)
    cv::filterSpeckles(d16, (o_.min_disparity / s - 1) * 16, o_.speckle_window_px,
                       std::max(1.0, std::round(o_.speckle_range_px * 16)));
  const cv::Mat textured = texture_mask(ml, o_.block_size, o_.min_texture);
  // Disparity in full-resolution pixels; NaN where SGBM found none or the texture is too weak.
  // At full resolution it is the result, so it must not be a kept buffer.
  cv::Mat disp = s > 1 ? m.disp : cv::Mat();
  disp.create(d16.size(), CV_32F);
  if (s > 1) m.disp = disp;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const int min_valid16 = o_.min_disparity / s * 16;
  for (int y = 0; y < d16.rows; ++y) {
    const short* src = d16.ptr<short>(y);
    const uchar* t = textured.ptr<uchar>(y);
    float* dst = disp.ptr<float>(y);
    for (int x = 0; x < d16.cols; ++x)
      dst[x] = src[x] >= min_valid16 && src[x] > 0 && t[x] ? src[x] * (float)s / 16.0f : nan;
  }
  if (s > 1) {
    GuidedUpsampleOptions uo;
    uo.factor = s;
    uo.max_guide_diff = o_.guide_max_diff;
    r.disparity_px = upsample_disparity_guided(disp, ml, gl, uo);
  } else {
    r.disparity_px = disp;
  }
  if (o_.subpixel != "sgbm") {
    BlockSubpixelOptions bo;
    bo.cost = o_.subpixel == "sad" ? BlockCost::kSad : BlockCost::kSsd;
    bo.window = o_.subpixel_window;
    bo.min_slope = o_.subpixel_min_slope;
    bo.max_change_px = o_.subpixel_max_change;
    bo.smooth_sigma_px = o_.subpixel_smooth;
    r.disparity_px = refine_disparity_block(gl_raw, gr_raw, r.disparity_px, bo);
  }
  if (o_.refine_iterations > 0) {
    SubpixelRefineOptions ro;
    ro.window = o_.refine_window;
    ro.iterations = o_.refine_iterations;
    r.disparity_px = refine_disparity_subpixel(gl_raw, gr_raw, r.disparity_px, ro);
  }
  r.depth_m = disparity_to_depth(r.disparity_px, bf_, o_.max_depth_m);
  return r;
}

cv::Mat disparity_to_depth(const cv::Mat& disp, double bf, double max_depth_m) {
  CV_Assert(disp.type() == CV_32FC1);
  cv::Mat depth(disp.size(), CV_32F);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < disp.rows; ++y) {
    const float* d = disp.ptr<float>(y);
    float* z = depth.ptr<float>(y);
    for (int x = 0; x < disp.cols; ++x) {
      const double v = d[x] > 0 ? bf / d[x] : -1.0;  // NaN compares false: no depth
      z[x] = v > 0 && v <= max_depth_m ? (float)v : nan;
    }
  }
  return depth;
}

cv::Mat texture_mask(const cv::Mat& grey, int block, double min_texture) {
  CV_Assert(grey.type() == CV_8UC1);
  cv::Mat gx, mag, mean;
  cv::Sobel(grey, gx, CV_16S, 1, 0, 3);
  gx = cv::abs(gx);
  gx.convertTo(mag, CV_32F, 1.0 / 8.0);  // a ramp of 1 grey level per px gives 8
  cv::boxFilter(mag, mean, CV_32F, cv::Size(block, block));
  cv::Mat mask;
  cv::compare(mean, min_texture, mask, cv::CMP_GE);
  return mask;
}

}  // namespace seamesh
