#include "seamesh/synth/sequence.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <thread>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/core/timer.h"
#include "seamesh/io/depth_image.h"
#include "seamesh/synth/random.h"
#ifdef SEAMESH_HAVE_WATER
#include "seamesh/water/degrade.h"
#include "seamesh/water/water_model.h"
#endif

namespace fs = std::filesystem;

namespace seamesh {

namespace {
// The first line after %YAML of every settings.yaml we write: how a previous
// output is recognised (and may be replaced).
const char* kSynthMarkerLine = "# seamesh synth: synthetic underwater RGB-D sequence";
}  // namespace

struct SynthSequence::Impl {
  SynthOptions o;
  PinholeCamera camera;
  synth::SeabedRelief relief;
  std::unique_ptr<synth::CameraPath> path;
  synth::SynthScene scene;
  std::unique_ptr<MeshRenderer> renderer;
#ifdef SEAMESH_HAVE_WATER
  WaterParams water;
#endif
  Impl(const SynthOptions& opt)
      : o(opt),
        relief(opt.relief_m, synth::Rng::mix(opt.seed ^ 0x5EAull), opt.seabed == "uniform" ? opt.seabed_tile_m : 0.0) {}
};

SynthSequence::SynthSequence(const SynthOptions& options) {
  options.check();
  impl_ = std::make_unique<Impl>(options);
  Impl& m = *impl_;
  m.camera = options.camera();
  const synth::SeabedRelief relief = m.relief;
  m.path = std::make_unique<synth::CameraPath>(options,
                                               [relief](double x, double y) { return relief.height_lowpass(x, y); });
  m.scene = synth::build_scene(options, *m.path, m.relief);
  RenderOptions ro;
  ro.near_m = 0.05;
  ro.far_m = 3.0 * options.max_depth_m;
  ro.background_bgr = {70, 52, 18};  // open water beyond the seabed: dark blue-green
  m.renderer = std::make_unique<MeshRenderer>(m.scene.mesh, ro);
#ifdef SEAMESH_HAVE_WATER
  if (options.water != "none") {
    m.water = water_preset(options.water);
    m.water.light.fx = options.fx;
    m.water.light.fy = options.fy;
    m.water.light.cx = options.cx_px();
    m.water.light.cy = options.cy_px();
  }
#endif
}

SynthSequence::~SynthSequence() = default;

const SynthOptions& SynthSequence::options() const { return impl_->o; }
size_t SynthSequence::size() const { return (size_t)impl_->o.frames; }
double SynthSequence::stamp_s(size_t i) const { return kSynthFirstStampS + (double)i / impl_->o.fps; }
Pose SynthSequence::T_world_cam(size_t i) const { return impl_->path->T_world_cam((double)i / impl_->o.fps); }
PinholeCamera SynthSequence::camera() const { return impl_->camera; }
const synth::SynthScene& SynthSequence::scene() const { return impl_->scene; }

Trajectory SynthSequence::ground_truth() const {
  Trajectory t;
  t.reserve(size());
  for (size_t i = 0; i < size(); ++i) t.push_back({stamp_s(i), T_world_cam(i)});
  return t;
}

RenderResult SynthSequence::render_exact(size_t i) const {
  if (i >= size()) throw Error(fmt::format("synth: frame {} out of range (sequence has {})", i, size()));
  return impl_->renderer->render(impl_->camera, T_world_cam(i));
}

Pose SynthSequence::T_left_right() const {
  Pose T = Pose::Identity();
  T.translation().x() = impl_->o.stereo_baseline_m;
  return T;
}

namespace {

// What the water does to a rendering seen from `r`'s camera; open water
// (nothing rendered) is far away: full veiling light.
#ifdef SEAMESH_HAVE_WATER
cv::Mat degrade_rendering(const cv::Mat& clean, const RenderResult& r, const WaterParams& water, double max_depth_m,
                          uint64_t seed) {
  cv::Mat range = r.depth_m.clone();
  range.setTo(cv::Scalar(3.0 * max_depth_m), r.mask == 0);
  return degrade_image(clean, range, water, seed);
}
#endif

cv::Mat blurred(const cv::Mat& color, double sigma) {
  if (sigma <= 0) return color;
  cv::Mat out;
  cv::GaussianBlur(color, out, cv::Size(0, 0), sigma);
  return out;
}

}  // namespace

RgbdFrame SynthSequence::frame(size_t i, cv::Mat* clean_bgr, cv::Mat* disparity_px) const {
  const Impl& m = *impl_;
  RenderResult r = render_exact(i);
  RgbdFrame f;
  f.index = (int)i;
  f.stamp_s = stamp_s(i);
  f.depth_stamp_s = f.stamp_s;  // rendered together
  f.color_path = fmt::format("synth:rgb/{:.6f}.png", f.stamp_s);
  f.depth_path = fmt::format("synth:depth/{:.6f}.png", f.stamp_s);
  const cv::Mat clean = blurred(r.color, m.o.blur_sigma_px);
  // Depth as the sensor reports it: range-limited and quantised like the PNG.
  f.depth_m = cv::Mat(r.depth_m.size(), CV_32F);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float max_d = (float)m.o.max_depth_m;
  for (int y = 0; y < r.depth_m.rows; ++y) {
    const float* src = r.depth_m.ptr<float>(y);
    float* dst = f.depth_m.ptr<float>(y);
    for (int x = 0; x < r.depth_m.cols; ++x) {
      const float d = src[x];
      dst[x] = d > 0 && d <= max_d ? (float)(std::lround(d * kSynthDepthFactor) / kSynthDepthFactor) : nan;
    }
  }
  const bool stereo = m.o.stereo_baseline_m > 0;
  cv::Mat right_clean;
  RenderResult rr;
  if (stereo) {
    rr = impl_->renderer->render(impl_->camera, T_world_cam(i) * T_left_right());
    right_clean = blurred(rr.color, m.o.blur_sigma_px);
    f.right_path = fmt::format("synth:right/{:.6f}.png", f.stamp_s);
  }
  if (m.o.water == "none") {
    f.color = clean;
    if (stereo) f.right = right_clean;
  } else {
#ifdef SEAMESH_HAVE_WATER
    // The water sees the true range, also beyond the sensor's.
    const uint64_t seed = synth::Rng::mix(m.o.seed * 0x9E3779B97F4A7C15ull + i + 1);
    f.color = degrade_rendering(clean, r, m.water, m.o.max_depth_m, seed);
    if (stereo) f.right = degrade_rendering(right_clean, rr, m.water, m.o.max_depth_m, synth::Rng::mix(seed ^ 0x52494748ull));
#else
    throw Error("synth: water degradation needs the water library, which this build lacks");
#endif
  }
  if (disparity_px && stereo) {
    const double bf = m.o.fx * m.o.stereo_baseline_m;
    *disparity_px = cv::Mat(r.depth_m.size(), CV_32F);
    for (int y = 0; y < r.depth_m.rows; ++y) {
      const float* z = r.depth_m.ptr<float>(y);
      const float* q = f.depth_m.ptr<float>(y);
      float* d = disparity_px->ptr<float>(y);
      for (int x = 0; x < r.depth_m.cols; ++x) d[x] = std::isnan(q[x]) ? nan : (float)(bf / z[x]);
    }
  }
  if (clean_bgr) *clean_bgr = clean;
  return f;
}

namespace {

std::string stamp_str(double s) { return fmt::format("{:.6f}", s); }

// A CV_32FC1 image as a float TIFF, atomically.
void write_float_tiff(const std::string& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  if (image.type() != CV_32FC1 || !cv::imencode(".tiff", image, bytes))
    throw IoError(fmt::format("cannot encode '{}' as a float TIFF", path));
  write_file_atomic(path, std::string(bytes.begin(), bytes.end()));
}

void prepare_out_dir(const std::string& out_dir) {
  std::error_code ec;
  if (fs::exists(out_dir, ec)) {
    if (!fs::is_directory(out_dir, ec)) throw IoError(fmt::format("synth: '{}' exists and is not a folder", out_dir));
    if (!fs::is_empty(out_dir, ec)) {
      // Replace only what is recognisably ours.
      bool ours = false;
      std::ifstream s(out_dir + "/settings.yaml");
      std::string line;
      for (int k = 0; k < 3 && std::getline(s, line); ++k) ours = ours || line == kSynthMarkerLine;
      if (!ours)
        throw IoError(fmt::format(
            "synth: output folder '{}' is not empty and holds no previous synth output; choose another --out", out_dir));
      for (const char* sub : {"rgb", "depth", "rgb_clean", "right", "disparity"}) fs::remove_all(fs::path(out_dir) / sub, ec);
      for (const char* file : {"rgb.txt", "depth.txt", "associations.txt", "groundtruth.txt", "markers.csv",
                               "water.yaml", "scene_preview.png", "settings.yaml"})
        fs::remove(fs::path(out_dir) / file, ec);
    }
  }
  ensure_directory(out_dir + "/rgb");
  ensure_directory(out_dir + "/depth");
}

std::string settings_yaml(const SynthOptions& o, const synth::SynthScene& scene) {
  std::ostringstream s;
  s << "%YAML:1.0\n" << kSynthMarkerLine << "\n";
  s << "# World frame of groundtruth.txt: z up, seabed mean level z = 0, metres; T_world_cam per line.\n";
  s << fmt::format("# Synth: seed {} path {} frames {} fps {} altitude_m {} speed_mps {} pitch_deg {} water {}\n",
                   o.seed, o.path, o.frames, o.fps, o.altitude_m, o.speed_mps, o.pitch_deg, o.water);
  s << fmt::format("# Scene: {} faces ({} seabed, {} rocks, {} markers), seabed {:.1f} x {:.1f} m\n",
                   scene.mesh.faces.size(), scene.seabed_faces, scene.rock_faces, scene.marker_faces,
                   scene.extent.width(), scene.extent.depth());
  s << "# Camera: ideal pinhole (no distortion); images are 8-bit BGR PNG, depth 16-bit PNG / DepthMapFactor.\n";
  s << fmt::format("Camera.fx: {:.6f}\nCamera.fy: {:.6f}\nCamera.cx: {:.6f}\nCamera.cy: {:.6f}\n", o.fx, o.fy,
                   o.cx_px(), o.cy_px());
  s << "Camera.k1: 0.0\nCamera.k2: 0.0\nCamera.p1: 0.0\nCamera.p2: 0.0\nCamera.k3: 0.0\n";
  s << fmt::format("Camera.width: {}\nCamera.height: {}\nCamera.fps: {:.6f}\n", o.width, o.height, o.fps);
  if (o.stereo_baseline_m > 0) {
    s << fmt::format("# Stereo: right camera {} m along x (rectified); Camera.bf = fx x baseline.\n",
                     o.stereo_baseline_m);
    s << fmt::format("Camera.bf: {:.6f}\nStereoDepth.enable: \"on\"\n", o.fx * o.stereo_baseline_m);
  } else {
    s << "Camera.bf: 40.0\n";
    s << "# The rendered depth is registered to the colour exactly: no occlusion edge makes a keypoint's depth\n"
         "# uncertain (a real depth camera's registration and stereo depth do).\n";
    s << "Tracking.depth_edge_px: 0\n";
  }
  s << "Camera.RGB: 1\nThDepth: 40.0\n";
  s << fmt::format("DepthMapFactor: {:.1f}\n", kSynthDepthFactor);
  s << "ORBextractor.nFeatures: 1000\nORBextractor.scaleFactor: 1.2\nORBextractor.nLevels: 8\n";
  s << "ORBextractor.iniThFAST: 20\nORBextractor.minThFAST: 7\n";
  return s.str();
}

}  // namespace

SynthSummary generate_sequence(const SynthOptions& options, const std::string& out_dir, bool write_clean,
                               const std::atomic<bool>* stop) {
  const Stopwatch total;
  const SynthSequence seq(options);
  const double setup_ms = total.elapsed_ms();
  prepare_out_dir(out_dir);
  const bool clean_too = write_clean && options.water != "none";
  if (clean_too) ensure_directory(out_dir + "/rgb_clean");
  const bool stereo = options.stereo_baseline_m > 0;
  if (stereo) {
    ensure_directory(out_dir + "/right");
    ensure_directory(out_dir + "/disparity");
  }
  const size_t n = seq.size();
  std::vector<std::string> stamps(n);
  for (size_t i = 0; i < n; ++i) stamps[i] = stamp_str(seq.stamp_s(i));

  unsigned n_threads = options.threads > 0 ? (unsigned)options.threads : std::max(1u, std::thread::hardware_concurrency());
  n_threads = (unsigned)std::min<size_t>(n_threads, n);
  std::atomic<size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&] {
    for (;;) {
      const size_t i = next.fetch_add(1);
      if (i >= n || (stop && stop->load())) return;
      try {
        cv::Mat clean, disparity;
        const RgbdFrame f = seq.frame(i, clean_too ? &clean : nullptr, stereo ? &disparity : nullptr);
        write_png(out_dir + "/rgb/" + stamps[i] + ".png", f.color);
        write_png(out_dir + "/depth/" + stamps[i] + ".png", depth_to_u16(f.depth_m, kSynthDepthFactor));
        if (clean_too) write_png(out_dir + "/rgb_clean/" + stamps[i] + ".png", clean);
        if (stereo) {
          write_png(out_dir + "/right/" + stamps[i] + ".png", f.right);
          disparity.setTo(0.0f, disparity != disparity);  // NaN -> 0 = none
          write_float_tiff(out_dir + "/disparity/" + stamps[i] + ".tiff", disparity);
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
        next = n;  // stop the others
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned k = 1; k < n_threads; ++k) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  if (stop && stop->load()) throw Interrupted("synth: interrupted while rendering the frames");

  std::ostringstream rgb, depth, assoc, gt, markers;
  rgb << "# color images\n# file: 'seamesh synth'\n# timestamp filename\n";
  depth << "# depth maps\n# file: 'seamesh synth'\n# timestamp filename\n";
  gt << "# ground truth trajectory\n# file: 'seamesh synth' (world frame: z up, seabed mean level z = 0)\n"
     << "# timestamp tx ty tz qx qy qz qw\n";
  for (size_t i = 0; i < n; ++i) {
    rgb << stamps[i] << " rgb/" << stamps[i] << ".png\n";
    depth << stamps[i] << " depth/" << stamps[i] << ".png\n";
    assoc << stamps[i] << " rgb/" << stamps[i] << ".png " << stamps[i] << " depth/" << stamps[i] << ".png\n";
    const auto v = pose_to_tum(seq.T_world_cam(i));
    gt << fmt::format("{} {:.6f} {:.6f} {:.6f} {:.9f} {:.9f} {:.9f} {:.9f}\n", stamps[i], v[0], v[1], v[2], v[3], v[4],
                      v[5], v[6]);
  }
  markers << "kind,label,code,x,y,z,nx,ny,nz,right_x,right_y,right_z,width_m,height_m\n";
  for (const auto& mk : seq.scene().markers)
    markers << fmt::format("{},{},{},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.3f},{:.3f}\n",
                           mk.kind, mk.label, mk.code, mk.top_center_world.x(), mk.top_center_world.y(),
                           mk.top_center_world.z(), mk.top_normal_world.x(), mk.top_normal_world.y(),
                           mk.top_normal_world.z(), mk.text_right_world.x(), mk.text_right_world.y(),
                           mk.text_right_world.z(), mk.top_width_m, mk.top_height_m);
  write_file_atomic(out_dir + "/rgb.txt", rgb.str());
  write_file_atomic(out_dir + "/depth.txt", depth.str());
  write_file_atomic(out_dir + "/associations.txt", assoc.str());
  write_file_atomic(out_dir + "/groundtruth.txt", gt.str());
  write_file_atomic(out_dir + "/markers.csv", markers.str());
#ifdef SEAMESH_HAVE_WATER
  if (options.water != "none")
    write_water_yaml(out_dir + "/water.yaml", water_preset(options.water),
                     {fmt::format("seed: {}", options.seed), "# written by seamesh synth"});
#endif
  // A picture of the whole scene from above, for a first look and the README.
  write_png(out_dir + "/scene_preview.png", render_preview(seq.scene().mesh, 960, 720).color);
  // settings.yaml last: its presence marks a complete output.
  write_file_atomic(out_dir + "/settings.yaml", settings_yaml(options, seq.scene()));

  SynthSummary sum;
  sum.out_dir = out_dir;
  sum.frames = n;
  sum.seconds = total.elapsed_ms() / 1000.0;
  sum.scene_faces = seq.scene().mesh.faces.size();
  sum.markers = seq.scene().markers.size();
  const auto gt_traj = seq.ground_truth();
  for (size_t i = 1; i < gt_traj.size(); ++i)
    sum.path_length_m += (gt_traj[i].T_world_cam.translation() - gt_traj[i - 1].T_world_cam.translation()).norm();
  spdlog::debug("synth: scene built in {:.0f} ms, {} frames on {} threads", setup_ms, n, n_threads);
  return sum;
}

}  // namespace seamesh
