#pragma once
// Synthetic underwater RGB-D sequences with exact ground truth, rendered by
// seamesh's own rasteriser (render/rasterizer.h): `seamesh synth` writes
// them in TUM RGB-D layout, `seamesh demo` streams or writes them.
//
// Frame i is stamped kFirstStampS + i / fps. Colour is the rendering,
// blurred by blur_sigma_px and, with a water type, degraded by the
// Jaffe-McGlamery model (water/degrade.h). Depth is the rendered z along the
// optical axis, cut at max_depth_m, quantised to 1/5000 m exactly as the
// 16-bit PNG stores it, so frame(i) equals what a reader gets from the files.
#include <atomic>
#include <memory>
#include <string>

#include "seamesh/core/camera.h"
#include "seamesh/core/pose.h"
#include "seamesh/core/rgbd_frame.h"
#include "seamesh/render/rasterizer.h"
#include "seamesh/synth/scene.h"
#include "seamesh/synth/synth_options.h"

namespace seamesh {

constexpr double kSynthFirstStampS = 1000000000.0;
constexpr double kSynthDepthFactor = 5000.0;

class SynthSequence {
 public:
  // Builds the scene and the path (about a second for the defaults).
  // Throws SettingsError when the options fail check() or the path cannot
  // be built.
  explicit SynthSequence(const SynthOptions& options);
  ~SynthSequence();
  SynthSequence(const SynthSequence&) = delete;
  SynthSequence& operator=(const SynthSequence&) = delete;

  const SynthOptions& options() const;
  size_t size() const;
  double stamp_s(size_t i) const;
  // Ground truth of frame i, world frame z up (see synth_options.h).
  Pose T_world_cam(size_t i) const;
  Trajectory ground_truth() const;
  PinholeCamera camera() const;
  const synth::SynthScene& scene() const;

  // Exact rendering of frame i: no blur, no water, no range cut or
  // quantisation (what the geometry tests compare against).
  RenderResult render_exact(size_t i) const;
  // Frame i as written to disk: colour BGR8 (degraded when options.water is
  // set), depth_m CV_32F metres with NaN for none, and with a stereo
  // baseline the right image (rendered and degraded the same way, its own
  // noise). When clean_bgr is given it receives the blurred colour before
  // the water; when disparity_px is given (stereo only) the exact disparity
  // fx x baseline / z of the unquantised depth, NaN where depth_m has none.
  // Thread-safe; throws Error when i >= size().
  RgbdFrame frame(size_t i, cv::Mat* clean_bgr = nullptr, cv::Mat* disparity_px = nullptr) const;
  // T_left_right of the stereo pair (identity rotation, baseline along x).
  Pose T_left_right() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct SynthSummary {
  std::string out_dir;
  size_t frames = 0;
  double seconds = 0;        // wall time of generate_sequence
  size_t scene_faces = 0;
  size_t markers = 0;
  double path_length_m = 0;
};

// Writes the sequence into out_dir in TUM RGB-D layout:
//   rgb/<stamp>.png (8-bit BGR), depth/<stamp>.png (16-bit, metres * 5000, 0 = none),
//   rgb.txt, depth.txt, associations.txt (ORB-SLAM2: `t rgb/x.png t depth/x.png`),
//   groundtruth.txt (`stamp tx ty tz qx qy qz qw`, T_world_cam), settings.yaml
//   (ORB-SLAM2 format: camera, DepthMapFactor 5000, ORBextractor.*),
//   markers.csv (each marker's label and pose), water.yaml (with a water type),
//   scene_preview.png (the whole scene from an oblique viewpoint),
//   and with write_clean, rgb_clean/<stamp>.png (the colour before the water).
//   With options.stereo_baseline_m > 0 also right/<stamp>.png (the right
//   camera) and disparity/<stamp>.tiff (float32 px, exact, 0 = none), and
//   settings.yaml gets Camera.bf = fx x baseline and StereoDepth.enable: on
//   (the dive runs on stereo depth; --set StereoDepth.enable=off gives the
//   same dive with the rendered depth).
// Stamps carry 6 decimals. Frames are rendered on options.threads threads;
// the bytes written do not depend on the thread count. An out_dir holding a
// previous synth output is replaced; any other non-empty folder is refused.
// Throws IoError naming the path, SettingsError for bad options, and
// Interrupted when `stop` is set while frames are rendered (the frames are
// then left unfinished: write into a folder that is discarded).
SynthSummary generate_sequence(const SynthOptions& options, const std::string& out_dir, bool write_clean = false,
                               const std::atomic<bool>* stop = nullptr);

}  // namespace seamesh
