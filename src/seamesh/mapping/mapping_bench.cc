// mapping_bench: the mesh mapper on a real RGB-D sequence with ground-truth
// poses, on one core. Prints per-frame mapping time medians (all frames,
// first 50, last 50), the map size table and the rendering fidelity.
//
//   mapping_bench [DATASET] [--every K] [--holdout] [--depth-time] [--gt-offset S] [--depth-offset S]
//                 [--set Mapping.key=value ...]
//
// DATASET defaults to ../shared/data/tum_fr1_rpy_150 (TUM fr1 camera).
// --holdout maps only frames i % K != 0 and renders at i % K == 0, so the
// fidelity is measured on frames the mapper never saw.
// --depth-time maps and evaluates depth at the pose of the depth image's
// stamp, colour at the colour stamp's (default: the colour pose for both,
// OfflineMapOptions::depth_time_poses).
#include <fmt/format.h>

#include <algorithm>
#include <iostream>
#include <opencv2/core.hpp>

#include "seamesh/core/camera.h"
#include "seamesh/core/error.h"
#include "seamesh/core/settings.h"
#include "seamesh/io/dataset.h"
#include "seamesh/mapping/map_eval.h"
#include "seamesh/mapping/offline_mapping.h"
#include "seamesh/render/rasterizer.h"

using namespace seamesh;

namespace {
double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  std::string dataset_path = std::string(SEAMESH_BENCH_DATA_DIR) + "/tum_fr1_rpy_150";
  int every = 5;
  bool holdout = false;
  bool colour_time_only = true;
  double gt_offset_s = 0.0, depth_offset_s = 0.0;
  bool pair_test = false;
  size_t frames = SIZE_MAX;
  std::string dump;
  Settings settings;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--every" && i + 1 < argc) every = std::max(1, std::atoi(argv[++i]));
    else if (a == "--frames" && i + 1 < argc) frames = static_cast<size_t>(std::atoi(argv[++i]));
    else if (a == "--dump" && i + 1 < argc) dump = argv[++i];
    else if (a == "--holdout") holdout = true;
    else if (a == "--depth-time") colour_time_only = false;
    else if (a == "--pair-test") pair_test = true;
    else if (a == "--gt-offset" && i + 1 < argc) gt_offset_s = std::atof(argv[++i]);
    else if (a == "--depth-offset" && i + 1 < argc) depth_offset_s = std::atof(argv[++i]);
    else if (a == "--set" && i + 1 < argc) {
      const std::string kv = argv[++i];
      const auto eq = kv.find('=');
      if (eq == std::string::npos) { std::cerr << "bad --set " << kv << "\n"; return 1; }
      settings.set(kv.substr(0, eq), kv.substr(eq + 1));
    } else dataset_path = a;
  }
  try {
    cv::setNumThreads(1);  // one core, as the target is stated
    const auto ds = open_dataset(dataset_path);
    auto gt = ds->ground_truth();
    if (!gt) throw Error(dataset_path + ": no ground truth");
    // Diagnostic: a clock offset added to the ground-truth stamps (is the
    // sensor-to-mocap time alignment what limits fidelity?).
    for (auto& p : *gt) p.stamp_s += gt_offset_s;
    const PinholeCamera cam(640, 480, 517.306408, 516.469215, 318.643040, 255.313989,
                            {0.262383, -0.953104, -0.005358, 0.002628, 1.163314});
    const MappingOptions opt = read_mapping_options(settings);
    if (pair_test) {
      // Diagnostic: the mesh of frame j alone rendered at frame i = j + d:
      // the consistency floor between two frames of this sequence.
      const PoseLookup lk(*gt);
      for (int d : {0, 1, 2, 5, 10, 25}) {
        std::vector<double> ps, de;
        for (size_t i = 30; i + 5 < ds->size(); i += 10) {
          OfflineMapOptions one;
          one.first = i - d;
          one.last = i - d + 1;
          const OfflineMapResult r1 = map_with_poses(*ds, cam, opt, lk, one);
          const TexturedMesh m1 = r1.mapper->build_mesh();
          const auto Ti = lk.at(ds->stamp_s(i), 0.02);
          if (!Ti || m1.num_faces() == 0) continue;
          const FidelityReport f1 = evaluate_fidelity(m1, *ds, cam, {i}, {*Ti});
          ps.push_back(f1.median_psnr_db);
          de.push_back(f1.median_depth_err_cm);
        }
        fmt::print("  pair test d={}: median PSNR {:.2f} dB, depth err {:.2f} cm ({} pairs)\n", d, median(ps), median(de),
                   ps.size());
      }
      return 0;
    }
    OfflineMapOptions run;
    run.last = frames;
    run.depth_time_poses = !colour_time_only;
    run.depth_stamp_offset_s = depth_offset_s;
    if (holdout) run.use_frame = [every](size_t i) { return i % every != 0; };
    const OfflineMapResult r = map_with_poses(*ds, cam, opt, PoseLookup(*gt), run);
    std::vector<double> t, c;
    for (const auto& s : r.stats) {
      t.push_back(s.time_ms);
      c.push_back(s.cpu_ms);
    }
    const size_t n = t.size();
    const size_t k = std::min<size_t>(50, n);
    fmt::print("mapping_bench: {} ({} frames mapped, {} skipped without pose)\n", dataset_path, n, r.skipped_no_pose);
    fmt::print("  time per frame, median   all {:.2f} ms   first {} {:.2f} ms   last {} {:.2f} ms   max {:.2f} ms\n",
               median(t), k, median({t.begin(), t.begin() + k}), k, median({t.end() - k, t.end()}),
               n ? *std::max_element(t.begin(), t.end()) : 0.0);
    std::vector<double> cs = c;
    std::sort(cs.begin(), cs.end());
    fmt::print("  CPU time per frame, median   all {:.2f} ms   first {} {:.2f} ms   last {} {:.2f} ms   p99 {:.2f} ms   "
               "max {:.2f} ms\n",
               median(c), k, median({c.begin(), c.begin() + k}), k, median({c.end() - k, c.end()}),
               cs.empty() ? 0.0 : cs[cs.size() * 99 / 100], cs.empty() ? 0.0 : cs.back());
    for (const auto& s : r.stats)  // the spikes, to see what they are
      if (s.cpu_ms > 4 * median(c))
        fmt::print("    slow frame {:>4}: CPU {:.1f} ms, wall {:.1f} ms, {} new triangles, {} window triangles\n", s.frame,
                   s.cpu_ms, s.time_ms, s.kept, s.window_triangles);
    MappingFrameStats sum;
    for (const auto& s : r.stats) {
      sum.sampled += s.sampled; sum.rejected_depth += s.rejected_depth; sum.rejected_plane += s.rejected_plane;
      sum.new_points += s.new_points; sum.kept += s.kept; sum.rejected_2d += s.rejected_2d;
      sum.rejected_edge_3d += s.rejected_edge_3d; sum.rejected_angle += s.rejected_angle;
      sum.rejected_overlap += s.rejected_overlap; sum.window_vertices += s.window_vertices;
    }
    fmt::print("  totals: sampled {} rejected_depth {} rejected_plane {} new_points {} | triangles kept {} "
               "rejected_2d {} rejected_edge_3d {} rejected_angle {} rejected_overlap {} | mean window vertices {}\n",
               sum.sampled, sum.rejected_depth, sum.rejected_plane, sum.new_points, sum.kept, sum.rejected_2d,
               sum.rejected_edge_3d, sum.rejected_angle, sum.rejected_overlap, n ? sum.window_vertices / int(n) : 0);
    const TexturedMesh mesh = r.mapper->build_mesh(TextureSource::kEnhanced);
    fmt::print("  mesh {} vertices, {} triangles, {} atlas pages\n", mesh.num_vertices(), mesh.num_faces(),
               mesh.pages.size());
    std::vector<Pose> mapped_poses;
    for (const auto& p : r.trajectory) mapped_poses.push_back(p.T_world_cam);
    const MapSizeReport size = map_size_report(mesh, *ds, cam, r.frames, mapped_poses);
    // Views: every k-th frame (held out ones with --holdout).
    std::vector<size_t> views;
    std::vector<Pose> view_poses, view_depth_poses;
    const PoseLookup lookup(*gt);
    for (size_t i = 0; i < std::min(ds->size(), frames); i += every)
      if (const auto T = lookup.at(ds->stamp_s(i), 0.02)) {
        views.push_back(i);
        view_poses.push_back(*T);
        const auto Td = lookup.at(ds->load(i).depth_stamp_s + depth_offset_s, 0.02);
        view_depth_poses.push_back(Td ? *Td : *T);
      }
    const FidelityReport fid =
        evaluate_fidelity(mesh, *ds, cam, views, view_poses, colour_time_only ? std::vector<Pose>{} : view_depth_poses);
    fmt::print("{}", format_map_eval(size, fid));
    for (const auto& v : fid.views)
      fmt::print("    view {:>4}  coverage {:5.1f}%  psnr {:5.2f}  ssim {:.3f}  depth err {:.2f} cm  brightness real/rendered {:.3f}\n",
                 v.frame, 100 * v.coverage, v.psnr_db, v.ssim, v.median_depth_err_cm, v.brightness_ratio);
    if (!dump.empty() && !views.empty()) {  // rendered vs real of the first view, for inspection
      const RenderResult rr = render_mesh(mesh, cam, view_poses[0]);
      cv::Mat both;
      cv::hconcat(rr.color, cam.undistort_image(ds->load(views[0]).color), both);
      write_png(dump, both);
    }
    fmt::print("  views: {}\n", holdout ? "held out (never mapped)" : "mapped frames");
  } catch (const std::exception& e) {
    std::cerr << "mapping_bench: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
