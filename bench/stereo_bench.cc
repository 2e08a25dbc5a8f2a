// stereo_bench: accuracy and speed of stereo depth (stereo/stereo_depth.h).
//
//   stereo_bench synth DIR   a `seamesh synth --stereo` dive: its rendered
//                            right images, true depth from depth/.
//   stereo_bench warp DIR    an RGB-D dataset (TUM, FLSea folder, ...): a
//                            virtual right camera `--baseline` m to the right,
//                            made by warping the real colour image with its
//                            real depth (plus fresh noise), so the texture
//                            and the geometry are real and the truth is the
//                            sensor's depth. It is not a real stereo camera:
//                            both views share the sensor's exposure and
//                            optics.
// For each variant of the options it prints the density, the share of
// pixels off by > 1 px disparity and > 5 % of depth, the median error, and
// the median ms per frame on one and on two OpenCV threads.
#include <algorithm>
#include <cmath>
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <ctime>
#include <string>
#include <vector>

#include "seamesh/core/settings.h"
#include "seamesh/core/stats.h"
#include "seamesh/core/timer.h"
#include "seamesh/eval/depth_error.h"
#include "seamesh/io/dataset.h"
#include "seamesh/stereo/stereo_depth.h"

using namespace seamesh;

namespace {

// CPU time of the calling thread, ms: on a loaded machine the wall time of a
// one-thread run includes waiting for a core, this does not.
double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

struct Pair {
  cv::Mat left, right, depth_m;
};

// The right view of (colour, depth) for a camera baseline_m to the right:
// each right pixel looks up the left image at x + d, d splatted from the
// left depth (nearest surface wins; holes take the farther neighbour).
cv::Mat virtual_right(const cv::Mat& left, const cv::Mat& depth_m, double bf, uint64_t seed) {
  cv::Mat dr(left.size(), CV_32F, cv::Scalar(-1.0f));
  for (int y = 0; y < left.rows; ++y)
    for (int x = 0; x < left.cols; ++x) {
      const float z = depth_m.at<float>(y, x);
      if (!(z > 0)) continue;
      const float d = (float)(bf / z);
      const float xr = x - d;
      for (int k : {(int)std::floor(xr), (int)std::ceil(xr)})
        if (k >= 0 && k < left.cols) dr.at<float>(y, k) = std::max(dr.at<float>(y, k), d);
    }
  for (int y = 0; y < dr.rows; ++y) {
    float* r = dr.ptr<float>(y);
    std::vector<float> from_left(dr.cols, -1.0f), from_right(dr.cols, -1.0f);
    for (int x = 0, last = -1; x < dr.cols; ++x) {
      if (r[x] >= 0) last = x;
      from_left[x] = last >= 0 ? r[last] : -1.0f;
    }
    for (int x = dr.cols - 1, last = -1; x >= 0; --x) {
      if (r[x] >= 0) last = x;
      from_right[x] = last >= 0 ? r[last] : -1.0f;
    }
    for (int x = 0; x < dr.cols; ++x)
      if (r[x] < 0) {
        const float a = from_left[x], b = from_right[x];
        r[x] = a < 0 ? std::max(b, 0.0f) : b < 0 ? a : std::min(a, b);
      }
  }
  cv::Mat mx(left.size(), CV_32F), my(left.size(), CV_32F);
  for (int y = 0; y < left.rows; ++y)
    for (int x = 0; x < left.cols; ++x) {
      mx.at<float>(y, x) = x + dr.at<float>(y, x);
      my.at<float>(y, x) = (float)y;
    }
  cv::Mat right, noise(left.size(), CV_16SC3);
  cv::remap(left, right, mx, my, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0, 2.0);
  cv::Mat r16;
  right.convertTo(r16, CV_16SC3);
  r16 += noise;
  r16.convertTo(right, CV_8UC3);
  return right;
}

struct Variant {
  std::string name;
  StereoOptions o;
};

void run(const std::vector<Pair>& pairs, double bf, const StereoOptions& base, const std::string& only) {
  std::vector<Variant> variants;
  variants.push_back({"default (half res, clahe)", base});
  Variant v{"full resolution", base};
  v.o.downscale = 1;
  variants.push_back(v);
  v = {"gradient refinement (2 steps)", base};
  v.o.subpixel = "sgbm";
  v.o.refine_iterations = 2;
  variants.push_back(v);
  v = {"subpixel sgbm (parabola only)", base};
  v.o.subpixel = "sgbm";
  variants.push_back(v);
  for (const char* cost : {"ssd", "sad"})
    for (int w : {9, 13}) {
      for (double sm : {0.0, 1.0}) {
        for (double mc : {2.0, 1.0, 0.6}) {
          if (std::string(cost) == "sad" && (w != 9 || mc != 1.0)) continue;
          v = {fmt::format("subpixel {}, window {}, smooth {}, max {}", cost, w, sm, mc), base};
          v.o.subpixel = cost;
          v.o.subpixel_window = w;
          v.o.subpixel_smooth = sm;
          v.o.subpixel_max_change = mc;
          variants.push_back(v);
        }
      }
    }
  v = {"no contrast equalisation", base};
  v.o.preprocess = "none";
  variants.push_back(v);
  v = {"sgbm 5 paths", base};
  v.o.matcher = "sgbm";
  variants.push_back(v);
  // The default once more: the machine's speed drifts when it is shared.
  variants.push_back({"default, again", base});
  if (!only.empty())
    variants.erase(std::remove_if(variants.begin(), variants.end(),
                                  [&](const Variant& x) { return x.name.find(only) == std::string::npos; }),
                   variants.end());
  fmt::print("{:<48} {:>8} {:>8} {:>9} {:>9} {:>9} {:>8} {:>8} {:>8}\n", "variant", "density", "> 1 px", "within 5%",
             "median m", "median px", "ms 1thr", "cpu 1thr", "ms 2thr");
  {
    // A first pass that is not timed: the first frames of a process run slower.
    StereoDepth warm(base, bf);
    for (const auto& p : pairs) warm.compute(p.left, p.right);
  }
  for (const auto& var : variants) {
    StereoDepth sd(var.o, bf);
    DepthErrorAccumulator acc(bf);
    std::vector<double> ms[2], cpu;
    for (int t : {1, 2}) {
      cv::setNumThreads(t);
      sd.compute(pairs[0].left, pairs[0].right);  // warm-up: first allocations and caches
      for (const auto& p : pairs) {
        Stopwatch sw;
        const double c0 = thread_cpu_ms();
        const StereoDepthResult r = sd.compute(p.left, p.right);
        ms[t - 1].push_back(sw.elapsed_ms());
        if (t == 1) cpu.push_back(thread_cpu_ms() - c0);
        if (t == 1) acc.add(r.depth_m, p.depth_m);
      }
    }
    const DepthErrorStats s = acc.stats();
    fmt::print("{:<48} {:>7.1f}% {:>7.2f}% {:>8.2f}% {:>9.4f} {:>9.3f} {:>8.2f} {:>8.2f} {:>8.2f}\n", var.name,
               100 * s.density, 100 * s.bad_1px, 100 * (1 - s.bad_5pct), s.median_abs_m, s.median_disp_px,
               median(ms[0]), median(cpu), median(ms[1]));
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("stereo_bench: stereo depth accuracy and speed");
  std::string mode, dir, format = "auto", only;
  int frames = 30, every = 1;
  double baseline = 0.12, fx_arg = 0;
  app.add_option("MODE", mode, "synth or warp")->required()->check(CLI::IsMember({"synth", "warp"}));
  app.add_option("DIR", dir, "Dataset folder")->required();
  app.add_option("--frames", frames, "Frames used")->capture_default_str();
  app.add_option("--every", every, "Use every K-th frame")->capture_default_str();
  app.add_option("--baseline", baseline, "warp: virtual baseline, m")->capture_default_str();
  app.add_option("--format", format, "Dataset layout")->capture_default_str();
  app.add_option("--only", only, "Run only the variants whose name contains this");
  app.add_option("--fx", fx_arg, "warp: focal length, px (default: Camera.fx of DIR/settings.yaml)");
  CLI11_PARSE(app, argc, argv);
  DatasetOptions dopt;
  dopt.format = format;
  const auto ds = open_dataset(dir, dopt);
  const Settings s = fx_arg > 0 ? Settings() : Settings::load(dir + "/settings.yaml");
  const double fx = fx_arg > 0 ? fx_arg : s.get_double("Camera.fx");
  const double bf = mode == "synth" ? s.get_double("Camera.bf") : fx * baseline;
  std::vector<Pair> pairs;
  double max_disp = 0;
  for (size_t i = 0; i < ds->size() && (int)pairs.size() < frames; i += every) {
    RgbdFrame f = ds->load(i);
    Pair p{f.color, f.right, f.depth_m};
    if (mode == "warp") p.right = virtual_right(f.color, f.depth_m, bf, 1000 + i);
    double lo, hi;
    cv::Mat valid = f.depth_m > 0;
    cv::minMaxLoc(f.depth_m, &lo, &hi, nullptr, nullptr, valid);
    max_disp = std::max(max_disp, bf / lo);
    pairs.push_back(p);
  }
  StereoOptions base;
  base.max_depth_m = 1e3;  // compare everything the matcher returns
  // The search range covers the nearest true depth (up to 256 px).
  base.num_disparities = std::min(256, (int)std::ceil(std::min(max_disp, 256.0) / 32.0) * 32);
  fmt::print("stereo_bench {} {}: {} frames {}x{}, bf {:.2f} px m, nearest true depth {:.2f} m -> {} disparities\n",
             mode, dir, pairs.size(), pairs[0].left.cols, pairs[0].left.rows, bf, bf / max_disp, base.num_disparities);
  run(pairs, bf, base, only);
  return 0;
}
