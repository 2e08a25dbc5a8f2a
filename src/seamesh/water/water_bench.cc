// water_bench: quality and speed of the water stage on the shared real data.
//
//   water_bench [--data DIR] [--models DIR] [--range-scale S] [--eval-step N] [--no-onnx]
//
// 1. Degrades tum_fr1_rpy_150 with Jerlov types 5 and 7 (range scale S, seed
//    = frame index), enhances the sequence in order with every back-end, and
//    prints medians over every eval-step-th frame: PSNR / SSIM vs the clean
//    frame, GFTT count and ORB RANSAC inliers to the next frame, each also
//    relative to the clean frames.
// 2. Speed: median ms per 640x480 frame on one thread (cv::setNumThreads(1)),
//    amortised estimation included.
// 3. Real underwater images: UIQM / UCIQE on U45, PSNR / SSIM on UIEB90 and
//    EUVP23, raw vs every back-end that works without depth.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "seamesh/core/timer.h"
#include "seamesh/water/degrade.h"
#include "seamesh/water/enhancer.h"
#include "seamesh/water/feature_metrics.h"
#include "seamesh/water/image_metrics.h"

namespace fs = std::filesystem;
using namespace seamesh;

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? std::nan("") : s / v.size();
}

struct Frame {
  cv::Mat bgr, depth_m;
};

std::vector<Frame> load_tum(const std::string& dir) {
  auto list = [&](const std::string& f) {
    std::ifstream in(dir + "/" + f);
    std::vector<std::pair<double, std::string>> v;
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream s(line);
      double t;
      std::string p;
      s >> t >> p;
      v.emplace_back(t, p);
    }
    return v;
  };
  auto rgb = list("rgb.txt"), depth = list("depth.txt");
  std::vector<Frame> out;
  for (const auto& r : rgb) {
    size_t best = 0;
    for (size_t j = 0; j < depth.size(); ++j)
      if (std::abs(depth[j].first - r.first) < std::abs(depth[best].first - r.first)) best = j;
    if (depth.empty() || std::abs(depth[best].first - r.first) > 0.02) continue;
    Frame f;
    f.bgr = cv::imread(dir + "/" + r.second, cv::IMREAD_COLOR);
    cv::Mat d16 = cv::imread(dir + "/" + depth[best].second, cv::IMREAD_UNCHANGED);
    d16.convertTo(f.depth_m, CV_32F, 1.0 / 5000.0);
    f.depth_m.setTo(std::numeric_limits<float>::quiet_NaN(), d16 == 0);
    out.push_back(f);
  }
  return out;
}

std::vector<std::string> images_in(const std::string& dir) {
  std::vector<std::string> v;
  if (!fs::is_directory(dir)) return v;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::string x = e.path().extension().string();
    std::transform(x.begin(), x.end(), x.begin(), ::tolower);
    if (x == ".png" || x == ".jpg" || x == ".jpeg") v.push_back(e.path().filename().string());
  }
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = SEAMESH_BENCH_DATA_DIR, models = SEAMESH_BENCH_MODELS_DIR;
  double range_scale = 2.0;
  int eval_step = 5;
  bool onnx = true;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--data" && i + 1 < argc) data = argv[++i];
    else if (a == "--models" && i + 1 < argc) models = argv[++i];
    else if (a == "--range-scale" && i + 1 < argc) range_scale = std::stod(argv[++i]);
    else if (a == "--eval-step" && i + 1 < argc) eval_step = std::stoi(argv[++i]);
    else if (a == "--no-onnx") onnx = false;
    else {
      std::fprintf(stderr, "usage: water_bench [--data DIR] [--models DIR] [--range-scale S] [--eval-step N] [--no-onnx]\n");
      return 2;
    }
  }
  cv::setNumThreads(1);
  const std::string model = models + "/dnnet/dnnet_uieb_n1_opset11.onnx";
  std::vector<std::string> methods = {"none", "physical", "classic"};
  if (onnx && fs::exists(model)) methods.push_back("onnx:" + model);
  auto label = [](const std::string& m) { return m.rfind("onnx:", 0) == 0 ? std::string("onnx") : m; };

  // ---- 1 + 2: TUM degraded ----
  std::vector<Frame> frames = load_tum(data + "/tum_fr1_rpy_150");
  std::printf("tum_fr1_rpy_150: %zu frames\n", frames.size());
  std::map<std::string, std::vector<double>> ms;
  if (!frames.empty()) {
    std::vector<double> zs;
    for (size_t i = 0; i < frames.size(); i += 10)
      for (int y = 0; y < 480; y += 8)
        for (int x = 0; x < 640; x += 8) {
          float d = frames[i].depth_m.at<float>(y, x);
          if (d > 0) zs.push_back(d * range_scale);
        }
    std::sort(zs.begin(), zs.end());
    std::printf("range scale %.2f: scene range p5 %.2f m, median %.2f m, p95 %.2f m\n", range_scale,
                zs[zs.size() / 20], zs[zs.size() / 2], zs[zs.size() * 19 / 20]);
    // Clean reference features.
    std::vector<double> clean_gftt(frames.size()), clean_inl(frames.size());
    for (size_t i = 0; i + 1 < frames.size(); i += eval_step) {
      clean_gftt[i] = gftt_count(frames[i].bgr);
      clean_inl[i] = orb_inlier_matches(frames[i].bgr, frames[i + 1].bgr);
    }
    for (const char* type : {"5", "7"}) {
      WaterParams p = water_preset(type);
      p.range_scale = range_scale;
      std::vector<cv::Mat> deg(frames.size());
      for (size_t i = 0; i < frames.size(); ++i) deg[i] = degrade_image(frames[i].bgr, frames[i].depth_m, p, i);
      std::printf("\nJerlov type %s, %zu frames, metrics on every %d-th frame (medians; rel = / clean)\n", type,
                  frames.size(), eval_step);
      std::printf("%-9s %8s %7s %7s %9s %8s %9s\n", "method", "PSNR", "SSIM", "GFTT", "GFTT rel", "ORBinl", "inl rel");
      for (const auto& m : methods) {
        EnhanceOptions o;
        o.method = m;
        auto e = make_enhancer(o);
        const bool is_onnx = label(m) == "onnx";
        std::vector<double> vp, vs, vg, vgr, vi, vir, t;
        cv::Mat prev;
        std::vector<cv::Mat> out(frames.size());
        for (size_t i = 0; i < frames.size(); ++i) {
          // The learned model is stateless: run it only where metrics are taken.
          bool need = (i % eval_step == 0) || (i > 0 && (i - 1) % eval_step == 0);
          if (is_onnx && !need) continue;
          Stopwatch sw;
          out[i] = e->enhance(deg[i], frames[i].depth_m);
          t.push_back(sw.elapsed_ms());
        }
        for (size_t i = 0; i + 1 < frames.size(); i += eval_step) {
          vp.push_back(psnr(out[i], frames[i].bgr));
          vs.push_back(ssim(out[i], frames[i].bgr));
          vg.push_back(gftt_count(out[i]));
          vgr.push_back(vg.back() / std::max(1.0, clean_gftt[i]));
          vi.push_back(orb_inlier_matches(out[i], out[i + 1]));
          vir.push_back(vi.back() / std::max(1.0, clean_inl[i]));
        }
        std::printf("%-9s %8.2f %7.4f %7.0f %9.3f %8.0f %9.3f   (mean PSNR %.2f, SSIM %.4f)\n", label(m).c_str(),
                    median(vp), median(vs), median(vg), median(vgr), median(vi), median(vir), mean(vp), mean(vs));
        auto& tt = ms[label(m)];
        tt.insert(tt.end(), t.begin(), t.end());
      }
    }
    std::printf("\nclean: GFTT median %.0f, ORB inliers median %.0f\n", median([&] {
                  std::vector<double> v;
                  for (size_t i = 0; i + 1 < frames.size(); i += eval_step) v.push_back(clean_gftt[i]);
                  return v;
                }()),
                median([&] {
                  std::vector<double> v;
                  for (size_t i = 0; i + 1 < frames.size(); i += eval_step) v.push_back(clean_inl[i]);
                  return v;
                }()));
    std::printf("\nspeed, 640x480, 1 thread, amortised estimation included (median / mean ms per frame):\n");
    for (const auto& m : methods)
      std::printf("  %-9s %8.3f / %8.3f  (%zu frames)\n", label(m).c_str(), median(ms[label(m)]),
                  mean(ms[label(m)]), ms[label(m)].size());
  }

  // ---- 3: real underwater images ----
  std::vector<std::string> flat_methods;
  for (const auto& m : methods)
    if (m != "physical") flat_methods.push_back(m);
  const std::string uw = data + "/underwater";
  {
    auto files = images_in(uw + "/u45");
    std::printf("\nU45 (%zu images), mean UIQM / UCIQE (physical: n/a, no depth):\n", files.size());
    for (const auto& m : flat_methods) {
      EnhanceOptions o;
      o.method = m;
      auto e = make_enhancer(o);
      std::vector<double> q, c;
      for (const auto& f : files) {
        cv::Mat img = cv::imread(uw + "/u45/" + f);
        if (img.empty()) continue;
        e->request_estimate();  // unrelated images: no temporal smoothing
        cv::Mat out = e->enhance(img, cv::Mat());
        q.push_back(uiqm(out));
        c.push_back(uciqe(out));
      }
      std::printf("  %-9s UIQM %.3f  UCIQE %.4f\n", m == "none" ? "raw" : label(m).c_str(), mean(q), mean(c));
    }
  }
  for (const char* set : {"uieb90", "euvp23"}) {
    auto files = images_in(uw + "/" + set + "/raw");
    std::printf("\n%s (%zu pairs), mean PSNR / SSIM vs reference (physical: n/a, no depth):\n", set, files.size());
    for (const auto& m : flat_methods) {
      EnhanceOptions o;
      o.method = m;
      auto e = make_enhancer(o);
      std::vector<double> vp, vs;
      int better = 0;
      for (const auto& f : files) {
        cv::Mat raw = cv::imread(uw + "/" + set + "/raw/" + f), ref = cv::imread(uw + "/" + set + "/reference/" + f);
        if (raw.empty() || ref.empty() || raw.size() != ref.size()) continue;
        e->request_estimate();
        cv::Mat out = e->enhance(raw, cv::Mat());
        vp.push_back(psnr(out, ref));
        vs.push_back(ssim(out, ref));
        better += vp.back() > psnr(raw, ref);
      }
      std::printf("  %-9s PSNR %.2f dB  SSIM %.4f  (PSNR above raw on %d/%zu)\n", m == "none" ? "raw" : label(m).c_str(),
                  mean(vp), mean(vs), better, vp.size());
    }
  }
  return 0;
}
