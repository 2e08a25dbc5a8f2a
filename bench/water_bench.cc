// water_bench: quality and speed of the water stage on the shared real data.
//
// `water_bench --help` lists the options.
//
// 1. Degrades tum_fr1_rpy_150 with Jerlov types 5 and 7 (range scale S, seed
//    = frame index), enhances the sequence in order with every back-end, and
//    prints medians over every eval-step-th frame: PSNR / SSIM vs the clean
//    frame, GFTT count and ORB RANSAC inliers to the next frame, each also
//    relative to the clean frames, and the GFTT count above an absolute
//    response (gftt_count_absolute, feature_metrics.h).
// 2. Speed: median ms per 640x480 frame on one thread (cv::setNumThreads(1)),
//    amortised estimation included.
// 3. Real underwater images: UIQM / UCIQE on U45, PSNR / SSIM on UIEB90 and
//    EUVP23, raw vs every back-end that works without depth.
// --speed: section 2 alone, several passes. --diag: the physical water
// estimate against the true parameters, over types, range scales, seeds and
// option variants (see run_diag).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "seamesh/core/error.h"
#include "seamesh/core/settings.h"
#include "seamesh/core/stats.h"
#include "seamesh/core/timer.h"
#include "seamesh/eval/image_metrics.h"
#include "seamesh/io/dataset.h"
#include "seamesh/pipeline/settings_reference.h"
#include "seamesh/water/degrade.h"
#include "seamesh/water/enhancer.h"
#include "seamesh/water/feature_metrics.h"
#include "seamesh/water/physical_enhancer.h"

namespace fs = std::filesystem;
using namespace seamesh;

namespace {

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? std::nan("") : s / v.size();
}

struct Frame {
  cv::Mat bgr, depth_m;
};

// Every frame of a dataset in memory, read through io::open_dataset.
std::vector<Frame> load_frames(const std::string& dir) {
  const auto ds = open_dataset(dir);
  std::vector<Frame> out;
  for (size_t i = 0; i < ds->size(); ++i) {
    RgbdFrame f = ds->load(i);
    out.push_back({f.color, f.depth_m});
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

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  std::string x;
  while (std::getline(ss, x, ',')) if (!x.empty()) v.push_back(x);
  return v;
}

// Enhance.* options with overrides "KEY=VALUE" (KEY with or without the
// "Enhance." prefix; "defaults" alone stands for none). Throws Error naming
// the argument when it is malformed or KEY is not a settings key.
EnhanceOptions enhance_options_with(const std::vector<std::string>& overrides) {
  Settings s;
  for (std::string kv : overrides) {
    if (kv == "defaults") continue;
    if (kv.rfind("Enhance.", 0) != 0) kv = "Enhance." + kv;
    apply_set_override(s, kv);
  }
  return read_enhance_options(s);
}

// --diag: the physical enhancer's final water estimate against the true
// parameters of the degradation (read only here, for the diagnosis), and
// PSNR / SSIM of the estimated and of the true water ("oracle": the same
// inversion with the true beta, B_inf, forward scatter G and no white
// balance). One row per enhancer variant (Enhance.* overrides "key=value").
void run_diag(const std::vector<Frame>& frames, const std::vector<std::string>& families,
              const std::vector<std::string>& types, const std::vector<double>& scales, const std::vector<int>& seeds,
              int eval_step, bool bins, double fs_ratio, const std::vector<std::string>& variants, int frame_step,
              double psf_angle, const std::vector<double>& veil) {
  std::printf("diag: estimated vs true water (beta per metre of range z = depth * scale; RGB; the truth of\n"
              "revised is its beta_B, of uwcnn its homogeneous global light)\n");
  std::printf("%-7s %-4s %5s %4s %-14s | %-17s | %-17s | %-17s | %-17s | %6s %6s %6s %6s\n", "family", "type", "scale",
              "seed", "variant", "beta_B", "beta_D", "B_inf", "wb", "PSNR0", "PSNR", "SSIM0", "SSIM");
  std::map<std::string, std::vector<double>> gain, ssim_gain;
  // One summary row per family, type and scale: the first variant's median PSNR / SSIM gain over seeds.
  std::vector<std::string> table;
  auto v3 = [](const std::array<double, 3>& v, double k) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%5.3f %5.3f %5.3f", v[0] * k, v[1] * k, v[2] * k);
    return std::string(buf);
  };
  for (const auto& family : families)
  for (const auto& type : types)
    for (double rs : scales) {
      std::vector<double> cell_gain, cell_ssim, cell_p0;
      for (int seed : seeds) {
        WaterParams p = water_preset(type);
        p.model = water_model_from_name(family);
        p.range_scale = rs;
        // A held-out forward scatter: G = fs_ratio * min beta (the presets use 0.5).
        if (fs_ratio >= 0) p.G = fs_ratio * std::min({p.beta[0], p.beta[1], p.beta[2]});
        if (psf_angle >= 0) p.psf_angle_rad = psf_angle;
        if (veil.size() == 3) p.veil = {veil[0], veil[1], veil[2]};
        std::vector<std::unique_ptr<PhysicalEnhancer>> enh;
        std::vector<EnhanceOptions> opts;
        for (const auto& v : variants) {
          EnhanceOptions o = enhance_options_with(split_list(v));
          o.method = "physical";
          opts.push_back(o);
          enh.push_back(std::make_unique<PhysicalEnhancer>(o));
        }
        PhysicalEnhancer orc(opts[0]);
        WaterEstimate w;
        {
          std::vector<float> zz;
          for (int y = 0; y < 480; y += 8)
            for (int x = 0; x < 640; x += 8) {
              float d = frames[0].depth_m.at<float>(y, x);
              if (d > 0) zz.push_back(d);
            }
          std::nth_element(zz.begin(), zz.begin() + zz.size() / 2, zz.end());
          w.median_depth_m = zz[zz.size() / 2];
        }
        for (int c = 0; c < 3; ++c) {
          w.beta[c] = p.beta[c] * rs;
          w.B_inf[c] = veiling_light(p)[c];
        }
        w.fs_G = p.model == WaterModel::kJaffe ? p.G * rs : 0.0;
        w.valid = true;
        orc.set_known_water(w);
        WaterPool pool;
        std::vector<double> p0, po, so, s0;
        std::vector<std::vector<double>> pe(enh.size()), se(enh.size()), ge(enh.size()), ga(enh.size()), br(enh.size());
        std::vector<double> g0, ga0;
        for (size_t i = 0; i < frames.size(); i += frame_step) {
          cv::Mat deg = degrade_image(frames[i].bgr, frames[i].depth_m, p, 100000ull * seed + i);
          std::vector<cv::Mat> outs;
          for (auto& e : enh) outs.push_back(e->enhance(deg, frames[i].depth_m));
          if (bins && i % 10 == 0) estimate_water(deg, frames[i].depth_m, opts[0], &pool);
          if (i % (eval_step * frame_step)) continue;
          cv::Mat b = orc.enhance(deg, frames[i].depth_m);
          p0.push_back(psnr(deg, frames[i].bgr));
          s0.push_back(ssim(deg, frames[i].bgr));
          po.push_back(psnr(b, frames[i].bgr));
          so.push_back(ssim(b, frames[i].bgr));
          const double cg = std::max(1, gftt_count(frames[i].bgr)), ca = std::max(1, gftt_count_absolute(frames[i].bgr));
          g0.push_back(gftt_count(deg) / cg);
          ga0.push_back(gftt_count_absolute(deg) / ca);
          for (size_t k = 0; k < enh.size(); ++k) {
            pe[k].push_back(psnr(outs[k], frames[i].bgr));
            br[k].push_back(cv::mean(outs[k]).dot(cv::Scalar(1, 1, 1)) /
                            std::max(1.0, cv::mean(frames[i].bgr).dot(cv::Scalar(1, 1, 1))));
            se[k].push_back(ssim(outs[k], frames[i].bgr));
            ge[k].push_back(gftt_count(outs[k]) / cg);
            ga[k].push_back(gftt_count_absolute(outs[k]) / ca);
          }
        }
        char cfg[64];
        std::snprintf(cfg, sizeof cfg, "%-7s %-4s %5.2f %4d", family.c_str(), type.c_str(), rs, seed);
        std::printf("%s %-14s | %s | %-17s | %s | %-17s | %6.2f %6.2f %6.4f %6.4f | GFTT rel %5.2f abs %5.2f (degraded)\n",
                    cfg, "true", v3(p.beta, 1).c_str(), "", v3(w.B_inf, 1).c_str(), "", median(p0), median(po),
                    median(s0), median(so), median(g0), median(ga0));
        gain["oracle"].push_back(median(po) - median(p0));
        for (size_t k = 0; k < enh.size(); ++k) {
          const WaterEstimate& e = enh[k]->estimate();
          std::printf("%s %-14s | %s | %s | %s | %s | %6.2f %6.2f %6.4f %6.4f | GFTT rel %5.2f abs %5.2f | "
                      "brightness / clean %.2f | evidence %.1f %.1f %.1f weight %.2f | fs phi %.2f\n", cfg,
                      variants[k].substr(0, 14).c_str(), v3(e.beta, 1 / rs).c_str(), v3(e.beta_D, 1 / rs).c_str(),
                      v3(e.B_inf, 1).c_str(), v3(e.wb_gain, 1).c_str(), median(p0), median(pe[k]), median(s0),
                      median(se[k]), median(ge[k]), median(ga[k]), median(br[k]), e.evidence[0], e.evidence[1],
                      e.evidence[2], e.water_weight, e.fs_bounded ? e.fs_phi : 0.0);
          gain[variants[k]].push_back(median(pe[k]) - median(p0));
          ssim_gain[variants[k]].push_back(median(se[k]) - median(s0));
        }
        cell_gain.push_back(median(pe[0]) - median(p0));
        cell_ssim.push_back(median(se[0]) - median(s0));
        cell_p0.push_back(median(p0));
        std::fflush(stdout);
        if (bins) {
          std::printf("   pooled bins: z(range m)  dark RGB  | true backscatter RGB | mean RGB\n");
          for (const auto& f : pool.frames)
            for (const auto& b : f) {
              double z = b.z * rs;
              std::printf("   %6.2f  %5.3f %5.3f %5.3f | %5.3f %5.3f %5.3f | %5.3f %5.3f %5.3f\n", z, b.dark[0], b.dark[1],
                          b.dark[2], p.B_inf[0] * (1 - std::exp(-p.beta[0] * z)),
                          p.B_inf[1] * (1 - std::exp(-p.beta[1] * z)), p.B_inf[2] * (1 - std::exp(-p.beta[2] * z)),
                          b.mean[0], b.mean[1], b.mean[2]);
            }
        }
      }
      char row[160];
      std::snprintf(row, sizeof row, "| %s | %s | %.1f | %.2f | %+.2f | %+.2f .. %+.2f | %+.3f |", family.c_str(),
                    type.c_str(), rs, median(cell_p0), median(cell_gain),
                    *std::min_element(cell_gain.begin(), cell_gain.end()),
                    *std::max_element(cell_gain.begin(), cell_gain.end()), median(cell_ssim));
      table.push_back(row);
    }
  std::printf("PSNR gain over degraded (min / median over configurations):\n");
  for (auto& [k, g] : gain)
    std::printf("  %-24s %6.2f / %6.2f dB\n", k.c_str(), *std::min_element(g.begin(), g.end()), median(g));
  std::printf("SSIM gain over degraded (min / median over configurations):\n");
  for (auto& [k, g] : ssim_gain)
    std::printf("  %-24s %+6.3f / %+6.3f\n", k.c_str(), *std::min_element(g.begin(), g.end()), median(g));
  std::printf("\nfirst variant, medians over seeds (markdown):\n");
  std::printf("| family | type | range scale | PSNR degraded dB | PSNR gain dB | gain min .. max | SSIM gain |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const auto& r : table) std::printf("%s\n", r.c_str());
}

// --clean: the physical enhancer on frames without water, in order; prints
// its final estimate and the medians of PSNR / SSIM of the output against
// its own input (identity: infinite PSNR, SSIM 1).
void run_clean(const std::vector<Frame>& frames, const std::string& label, const EnhanceOptions& base) {
  EnhanceOptions o = base;
  o.method = "physical";
  PhysicalEnhancer e(o);
  std::vector<double> p, s, str;
  for (size_t i = 0; i < frames.size(); ++i) {
    cv::Mat out = e.enhance(frames[i].bgr, frames[i].depth_m);
    if (i % 5) continue;
    p.push_back(std::min(99.0, psnr(out, frames[i].bgr)));
    s.push_back(ssim(out, frames[i].bgr));
    str.push_back(e.estimate().strength);
  }
  const WaterEstimate& w = e.estimate();
  std::printf("clean %s (%zu frames): PSNR output vs input median %.2f dB (min %.2f), SSIM median %.4f; water strength "
              "median %.3f; final estimate beta %.3f %.3f %.3f B_inf %.3f %.3f %.3f wb %.3f %.3f %.3f evidence %.2f "
              "%.2f %.2f weight %.2f\n",
              label.c_str(), frames.size(), median(p), *std::min_element(p.begin(), p.end()), median(s), median(str),
              w.beta[0], w.beta[1], w.beta[2], w.B_inf[0], w.B_inf[1], w.B_inf[2], w.wb_gain[0], w.wb_gain[1],
              w.wb_gain[2], w.evidence[0], w.evidence[1], w.evidence[2], w.water_weight);
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = SEAMESH_BENCH_DATA_DIR, models = SEAMESH_BENCH_MODELS_DIR;
  double range_scale = 2.0;
  int eval_step = 5;
  bool no_onnx = false, diag = false, bins = false;
  double fs_ratio = -1;
  bool speed_only = false, no_real = false, clean = false;
  std::vector<std::string> set_overrides;
  int frame_step = 1;
  int speed_reps = 3;
  std::vector<std::string> only_methods;
  std::string dump_dir;  // --dump DIR: writes the middle evaluated frame of every type and method
  std::vector<std::string> diag_types = {"3", "5", "7", "9"};
  std::vector<std::string> diag_families = {"jaffe"};
  std::vector<double> diag_scales = {1.5, 2.0, 3.0};
  std::vector<int> diag_seeds = {0};
  std::string variants = "defaults";
  double psf_angle = -1;
  std::vector<double> psf_veil;

  CLI::App app{"Quality and speed of the water stage on the shared real data: tum_fr1_rpy_150 degraded and enhanced, "
               "per-frame speed, and real underwater images (U45, UIEB90, EUVP23)."};
  app.add_option("--data", data, "Folder holding tum_fr1_rpy_150/ and underwater/")->capture_default_str();
  app.add_option("--models", models, "Folder holding dnnet/dnnet_uieb_n1_opset11.onnx")->capture_default_str();
  app.add_option("--range-scale", range_scale, "Scene range = depth x S when degrading")->capture_default_str();
  app.add_option("--eval-step", eval_step, "Metrics on every N-th frame")
      ->capture_default_str()->check(CLI::PositiveNumber);
  app.add_flag("--no-onnx", no_onnx, "Leave out the learned enhancer");
  app.add_flag("--no-real", no_real, "Leave out the real underwater image sets");
  app.add_option("--methods", only_methods, "Only these back-ends: none,physical,classic,onnx")->delimiter(',');
  app.add_option("--set", set_overrides, "Enhance.KEY override KEY=VALUE or Enhance.KEY=VALUE (repeatable; an unknown key is an error), for section 1 and --speed")
      ->allow_extra_args(false);
  app.add_option("--dump", dump_dir, "Write the middle evaluated frame of every type and method to DIR");
  app.add_flag("--speed", speed_only, "Speed alone: type 5, every back-end but the learned one, several passes");
  app.add_option("--speed-reps", speed_reps, "Passes over the sequence with --speed")->capture_default_str();
  app.add_flag("--clean", clean, "The physical enhancer on the clean frames (and --clean-dir DATASET): output vs input");
  std::vector<std::string> clean_dirs;
  app.add_option("--clean-dir", clean_dirs, "--clean: further clean RGB-D datasets")->delimiter(',');
  app.add_flag("--diag", diag, "The physical water estimate against the true parameters (see run_diag)");
  app.add_option("--families", diag_families, "--diag: water models jaffe,revised,uwcnn,psf")
      ->delimiter(',')->capture_default_str();
  app.add_option("--types", diag_types, "--diag: Jerlov types, e.g. 3,5,7,9")->delimiter(',')->capture_default_str();
  app.add_option("--scales", diag_scales, "--diag: range scales, e.g. 1.5,2,3")->delimiter(',')->capture_default_str();
  app.add_option("--seeds", diag_seeds, "--diag: degradation seeds")->delimiter(',')->capture_default_str();
  app.add_option("--frame-step", frame_step, "--diag: use every N-th frame")
      ->capture_default_str()->check(CLI::PositiveNumber);
  app.add_flag("--bins", bins, "--diag: print the pooled backscatter bins against the truth");
  app.add_option("--fs-ratio", fs_ratio, "--diag: degrade with G = K * min beta instead of the preset rule (0.5)");
  app.add_option("--psf-angle", psf_angle, "--diag, family psf: the small-angle scattering angle (rad) instead of the default");
  app.add_option("--veil", psf_veil, "--diag, family psf: the veiling light R,G,B instead of the derived one")
      ->delimiter(',')->expected(3);
  app.add_option("--variants", variants,
                 "--diag: enhancer variants \"k=v,k=v;k=v\" (Enhance.k overrides, one row each; defaults = none)")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  const bool onnx = !no_onnx, real = !no_real;
  std::vector<std::string> diag_variants;
  {
    std::stringstream ss(variants);
    std::string x;
    while (std::getline(ss, x, ';')) diag_variants.push_back(x);
  }
  cv::setNumThreads(1);
  // --set KEY=VALUE: Enhance.* overrides for section 1 and --speed.
  EnhanceOptions base;
  try {
    base = enhance_options_with(set_overrides);
    for (const std::string& v : diag_variants) enhance_options_with(split_list(v));
  } catch (const Error& e) {
    std::fprintf(stderr, "water_bench: %s\n", e.what());
    return 2;
  }
  const std::string model = models + "/dnnet/dnnet_uieb_n1_opset11.onnx";
  std::vector<std::string> methods = {"none", "physical", "classic"};
  if (onnx && fs::exists(model)) methods.push_back("onnx:" + model);
  auto label = [](const std::string& m) { return m.rfind("onnx:", 0) == 0 ? std::string("onnx") : m; };
  if (!only_methods.empty()) {
    std::vector<std::string> keep;
    for (const auto& m : methods)
      if (std::find(only_methods.begin(), only_methods.end(), label(m)) != only_methods.end()) keep.push_back(m);
    methods = keep;
  }

  // ---- 1 + 2: TUM degraded ----
  std::vector<Frame> frames = load_frames(data + "/tum_fr1_rpy_150");
  std::printf("tum_fr1_rpy_150: %zu frames\n", frames.size());
  if (speed_only) {
    // Speed alone: type 5 at the range scale, every back-end without the
    // learned one, `speed_reps` passes over the sequence.
    if (frames.empty()) return 1;
    WaterParams p = water_preset("5");
    p.range_scale = range_scale;
    std::vector<cv::Mat> deg;
    for (size_t i = 0; i < frames.size(); ++i) deg.push_back(degrade_image(frames[i].bgr, frames[i].depth_m, p, i));
    std::printf("speed, 640x480, 1 thread, type 5, %d passes (ms per frame: wall median / mean, thread CPU median / mean)\n",
                speed_reps);
    for (const char* m : {"none", "physical", "classic"}) {
      std::vector<double> t, tc;
      for (int r = 0; r < speed_reps; ++r) {
        EnhanceOptions o = base;
        o.method = m;
        auto e = make_enhancer(o);
        for (size_t i = 0; i < frames.size(); ++i) {
          Stopwatch sw;
          CpuStopwatch cpu;
          cv::Mat out = e->enhance(deg[i], frames[i].depth_m);
          t.push_back(sw.elapsed_ms());
          tc.push_back(cpu.elapsed_ms());
        }
      }
      std::printf("  %-9s wall %7.3f / %7.3f   cpu %7.3f / %7.3f\n", m, median(t), mean(t), median(tc), mean(tc));
    }
    return 0;
  }
  if (clean) {
    run_clean(frames, "tum_fr1_rpy_150", base);
    for (const auto& d : clean_dirs) run_clean(load_frames(d), d, base);
    return 0;
  }
  if (diag) {
    if (frames.empty()) return 1;
    run_diag(frames, diag_families, diag_types, diag_scales, diag_seeds, eval_step, bins, fs_ratio, diag_variants, frame_step,
             psf_angle, psf_veil);
    return 0;
  }
  std::map<std::string, std::vector<double>> ms, cpu_ms;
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
    std::vector<double> clean_gftt(frames.size()), clean_inl(frames.size()), clean_abs(frames.size());
    for (size_t i = 0; i + 1 < frames.size(); i += eval_step) {
      clean_gftt[i] = gftt_count(frames[i].bgr);
      clean_abs[i] = gftt_count_absolute(frames[i].bgr);
      clean_inl[i] = orb_inlier_matches(frames[i].bgr, frames[i + 1].bgr);
    }
    for (const char* type : {"5", "7"}) {
      WaterParams p = water_preset(type);
      p.range_scale = range_scale;
      std::vector<cv::Mat> deg(frames.size());
      for (size_t i = 0; i < frames.size(); ++i) deg[i] = degrade_image(frames[i].bgr, frames[i].depth_m, p, i);
      std::printf("\nJerlov type %s, %zu frames, metrics on every %d-th frame (medians; rel = / clean)\n", type,
                  frames.size(), eval_step);
      std::printf("%-9s %8s %7s %7s %9s %8s %9s %8s %8s\n", "method", "PSNR", "SSIM", "GFTT", "GFTT rel", "ORBinl",
                  "inl rel", "GFTTabs", "abs rel");
      for (const auto& m : methods) {
        EnhanceOptions o = base;
        o.method = m;
        auto e = make_enhancer(o);
        const bool is_onnx = label(m) == "onnx";
        std::vector<double> vp, vs, vg, vgr, vi, vir, t, tc, va, var;
        cv::Mat prev;
        std::vector<cv::Mat> out(frames.size());
        for (size_t i = 0; i < frames.size(); ++i) {
          // The learned model is stateless: run it only where metrics are taken.
          bool need = (i % eval_step == 0) || (i > 0 && (i - 1) % eval_step == 0);
          if (is_onnx && !need) continue;
          Stopwatch sw;
          CpuStopwatch cpu;
          out[i] = e->enhance(deg[i], frames[i].depth_m);
          t.push_back(sw.elapsed_ms());
          tc.push_back(cpu.elapsed_ms());
        }
        if (!dump_dir.empty()) {
          fs::create_directories(dump_dir);
          const size_t mid = (frames.size() / 2) / eval_step * eval_step;
          cv::imwrite(dump_dir + "/type" + type + "_" + label(m) + ".png", out[mid]);
          cv::imwrite(dump_dir + "/clean.png", frames[mid].bgr);
        }
        for (size_t i = 0; i + 1 < frames.size(); i += eval_step) {
          vp.push_back(psnr(out[i], frames[i].bgr));
          vs.push_back(ssim(out[i], frames[i].bgr));
          vg.push_back(gftt_count(out[i]));
          vgr.push_back(vg.back() / std::max(1.0, clean_gftt[i]));
          va.push_back(gftt_count_absolute(out[i]));
          var.push_back(va.back() / std::max(1.0, clean_abs[i]));
          vi.push_back(orb_inlier_matches(out[i], out[i + 1]));
          vir.push_back(vi.back() / std::max(1.0, clean_inl[i]));
        }
        std::printf("%-9s %8.2f %7.4f %7.0f %9.3f %8.0f %9.3f %8.0f %8.3f   (mean PSNR %.2f, SSIM %.4f)\n",
                    label(m).c_str(), median(vp), median(vs), median(vg), median(vgr), median(vi), median(vir),
                    median(va), median(var), mean(vp), mean(vs));
        if (auto* pe = dynamic_cast<PhysicalEnhancer*>(e.get()); pe && pe->noise().valid) {
          // The degradation's luma noise for grey pixels: sum k_c^2 (shot I + read^2) + rounding.
          const double k2 = 0.114 * 0.114 + 0.587 * 0.587 + 0.299 * 0.299;
          const NoiseModel& n = pe->noise();
          std::printf("          luma noise estimate var = a Y + b: a %.4f b %.3f DN^2 (degradation, grey pixels: a %.4f b %.3f)\n",
                      n.a[0], n.b[0], k2 * p.shot_dn2_per_dn, k2 * p.read_sigma_dn * p.read_sigma_dn + 1.0 / 12);
        }
        auto& tt = ms[label(m)];
        tt.insert(tt.end(), t.begin(), t.end());
        auto& ttc = cpu_ms[label(m)];
        ttc.insert(ttc.end(), tc.begin(), tc.end());
      }
    }
    std::printf("\nclean: GFTT absolute median %.0f\n", median([&] {
                  std::vector<double> v;
                  for (size_t i = 0; i + 1 < frames.size(); i += eval_step) v.push_back(clean_abs[i]);
                  return v;
                }()));
    std::printf("clean: GFTT median %.0f, ORB inliers median %.0f\n", median([&] {
                  std::vector<double> v;
                  for (size_t i = 0; i + 1 < frames.size(); i += eval_step) v.push_back(clean_gftt[i]);
                  return v;
                }()),
                median([&] {
                  std::vector<double> v;
                  for (size_t i = 0; i + 1 < frames.size(); i += eval_step) v.push_back(clean_inl[i]);
                  return v;
                }()));
    std::printf(
        "\nspeed, 640x480, 1 thread, amortised estimation included (ms per frame; wall median / mean, thread CPU "
        "median / mean):\n");
    for (const auto& m : methods)
      std::printf("  %-9s wall %8.3f / %8.3f   cpu %8.3f / %8.3f  (%zu frames)\n", label(m).c_str(),
                  median(ms[label(m)]), mean(ms[label(m)]), median(cpu_ms[label(m)]), mean(cpu_ms[label(m)]),
                  ms[label(m)].size());
  }

  if (!real) return 0;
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
