// mapping_bench: the mesh mapper on a real RGB-D sequence with ground-truth
// (or given) poses, on one core. Prints per-frame mapping time medians (all
// frames, first 50, last 50), the map size table and the rendering fidelity.
// `mapping_bench --help` lists the options.
//
// --poses maps and renders with a TUM trajectory (e.g. `seamesh run`'s
// trajectory.tum) instead of the dataset's ground truth. --drift D gives the
// mapper the poses of a drifting localisation; with Mapping.refine_poses the
// views are rendered at the refined poses, and both trajectories' position
// error is printed. --eval-rs S renders every view as a rolling-shutter
// camera (velocity from the ground truth), as the real images were taken.
// --static-bound is an upper bound of what texturing can give with these
// poses: the PSNR that the best possible static texture would reach at the
// views. --holdout measures fidelity on frames the mapper never saw.
// --depth-time: OfflineMapOptions::depth_time_poses.
#include <fmt/format.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <iostream>
#include <limits>
#include <optional>
#include <opencv2/core.hpp>

#include "seamesh/core/camera.h"
#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/core/settings.h"
#include "seamesh/core/stats.h"
#include "seamesh/eval/image_metrics.h"
#include "seamesh/eval/trajectory_noise.h"
#include "seamesh/io/dataset.h"
#include "seamesh/io/trajectory_io.h"
#include "seamesh/mapping/map_eval.h"
#include "seamesh/mapping/offline_mapping.h"
#include "seamesh/pipeline/settings_reference.h"
#include "seamesh/render/rasterizer.h"
#include <opencv2/imgproc.hpp>

using namespace seamesh;

namespace {
RollingShutter view_rolling_shutter(const PoseLookup& lk, double stamp_s, const PinholeCamera& cam, double line_s) {
  return rolling_shutter_at(lk, stamp_s, cam, line_s);
}
}  // namespace

int main(int argc, char** argv) {
  std::string dataset_path = std::string(SEAMESH_BENCH_DATA_DIR) + "/tum_fr1_rpy_150";
  int every = 5;
  bool holdout = false;
  bool depth_time = false;
  double gt_offset_s = 0.0, depth_offset_s = 0.0;
  double drift_mm = 0.0;  // --drift: random-walk error added to the given poses
  unsigned drift_seed = 7;
  bool pair_test = false, age_test = false, shift_test = false, vertex_colours = false, static_bound = false;
  std::string poses_path;
  double eval_rs_line_s = 0.0;  // render the views as a rolling-shutter camera with this line time
  size_t frames = SIZE_MAX;
  std::string dump;
  size_t dump_view = 0;  // index into the rendered views
  std::vector<std::string> sets;

  CLI::App app{"The mesh mapper on a real RGB-D sequence with ground-truth (or given) poses, on one core: per-frame "
               "mapping time medians, the map size table and the rendering fidelity."};
  app.add_option("dataset", dataset_path, "RGB-D sequence with the TUM fr1 camera (settings/tum_fr1.yaml)")
      ->capture_default_str();
  app.add_option("--poses", poses_path, "Map and render with this TUM trajectory instead of the ground truth");
  app.add_option("--drift", drift_mm,
                 "Give the mapper the ground truth times a random walk of D mm and D/20 deg per sqrt(s) "
                 "(eval/trajectory_noise.h)");
  app.add_option("--drift-seed", drift_seed, "Seed of --drift's random walk")->capture_default_str();
  app.add_option("--every", every, "Render every K-th frame as a view")
      ->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--frames", frames, "Map only the first N frames");
  app.add_flag("--holdout", holdout, "Map only frames i % K != 0 and render at i % K == 0 (views never mapped)");
  app.add_flag("--depth-time", depth_time,
               "Map and evaluate depth at the pose of the depth image's stamp (default: the colour pose for both)");
  app.add_option("--gt-offset", gt_offset_s, "Seconds added to the ground-truth stamps (time-alignment probe)");
  app.add_option("--depth-offset", depth_offset_s, "Seconds added to the depth stamps");
  app.add_option("--eval-rs", eval_rs_line_s,
                 "Render the views as a rolling-shutter camera with S s/row (pair with "
                 "--set Mapping.rolling_shutter_line_s=S)");
  app.add_option("--set", sets, "Mapping option override KEY=VALUE (repeatable), e.g. Mapping.revisit=false")
      ->allow_extra_args(false);
  auto* diag = app.add_option_group("diagnostics", "Where the loss of fidelity comes from (one at a time)");
  diag->add_flag("--pair-test", pair_test, "One frame's mesh rendered d frames later");
  diag->add_flag("--age-test", age_test,
                 "Error by how many frames a pixel's face was made from the view, by depth agreement and error size");
  diag->add_flag("--shift-test", shift_test, "PSNR after the best whole-image shift and after blurring");
  diag->add_flag("--vertex-colours", vertex_colours, "The mesh without its texture");
  diag->add_flag("--static-bound", static_bound,
                 "PSNR the best possible static texture would reach at the views (mesh geometry and real depth)");
  app.add_option("--dump", dump, "Write rendered | real | |difference| of one view to this PNG");
  app.add_option("--dump-view", dump_view, "Index of the rendered view that --dump writes")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  const bool colour_time_only = !depth_time;
  Settings settings;
  // An unknown key is an error, as in the CLI (it was ignored: a misspelt
  // or removed option measured the defaults).
  for (const auto& kv : sets) {
    try {
      apply_set_override(settings, kv);
    } catch (const Error& e) {
      std::cerr << "mapping_bench: " << e.what() << "\n";
      return 1;
    }
  }
  try {
    cv::setNumThreads(1);  // one core, as the target is stated
    const auto ds = open_dataset(dataset_path);
    auto gt = poses_path.empty() ? ds->ground_truth() : std::optional<Trajectory>(read_tum(poses_path));
    if (!gt) throw Error(dataset_path + ": no ground truth");
    // Diagnostic: a clock offset added to the ground-truth stamps (is the
    // sensor-to-mocap time alignment what limits fidelity?).
    for (auto& p : *gt) p.stamp_s += gt_offset_s;
    // The ground truth as read (the --drift runs are measured against it).
    const Trajectory truth = *gt;
    // Poses of a drifting localisation (odometry, DVL/INS).
    if (drift_mm > 0) *gt = with_random_walk_drift(*gt, drift_mm, drift_mm / 20, drift_seed);
    const PinholeCamera cam = read_camera(Settings::load(SEAMESH_SETTINGS_DIR "/tum_fr1.yaml"));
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
          const FidelityReport f1 =
              evaluate_fidelity(m1, *ds, cam, {i}, {*Ti}, {},
                                {view_rolling_shutter(lk, ds->stamp_s(i), cam, eval_rs_line_s)});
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
    const PoseLookup lookup(*gt);  // the given poses
    const OfflineMapResult r = map_with_poses(*ds, cam, opt, lookup, run);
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
    double c_sum = 0;
    for (double v : c) c_sum += v;
    fmt::print("  CPU time per frame, median   all {:.2f} ms   first {} {:.2f} ms   last {} {:.2f} ms   p99 {:.2f} ms   "
               "max {:.2f} ms   mean {:.2f} ms\n",
               median(c), k, median({c.begin(), c.begin() + k}), k, median({c.end() - k, c.end()}),
               cs.empty() ? 0.0 : cs[cs.size() * 99 / 100], cs.empty() ? 0.0 : cs.back(), n ? c_sum / n : 0.0);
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
      sum.revisited += s.revisited;
    }
    fmt::print("  totals: sampled {} rejected_depth {} rejected_plane {} new_points {} | triangles kept {} "
               "rejected_2d {} rejected_edge_3d {} rejected_angle {} rejected_overlap {} | mean window vertices {} | "
               "revisited {}\n",
               sum.sampled, sum.rejected_depth, sum.rejected_plane, sum.new_points, sum.kept, sum.rejected_2d,
               sum.rejected_edge_3d, sum.rejected_angle, sum.rejected_overlap, n ? sum.window_vertices / int(n) : 0,
               sum.revisited);
    if (opt.refine_poses) {
      std::vector<double> mm, deg;
      size_t applied = 0;
      for (const auto& s : r.stats) {
        if (s.refine_points > 0) ++applied;
        mm.push_back(s.refine_mm);
        deg.push_back(s.refine_deg);
      }
      fmt::print("  pose refinement: applied on {} of {} frames, step median {:.2f} mm {:.3f} deg\n", applied,
                 r.stats.size(), median(mm), median(deg));
    }
    if (opt.refine_poses || drift_mm > 0) {
      // Position error of the given and of the mapped poses against the ground truth.
      const PoseLookup true_lookup(truth);
      double se_given = 0, se_mapped = 0;
      size_t n_pos = 0;
      for (const auto& p : r.trajectory) {
        const auto Tt = true_lookup.at(p.stamp_s, 0.02), Tg = lookup.at(p.stamp_s, 0.02);
        if (!Tt || !Tg) continue;
        se_given += (Tt->translation() - Tg->translation()).squaredNorm();
        se_mapped += (Tt->translation() - p.T_world_cam.translation()).squaredNorm();
        ++n_pos;
      }
      fmt::print("  position RMS against the ground truth: given poses {:.1f} mm, mapped poses {:.1f} mm\n",
                 1000 * std::sqrt(se_given / std::max<size_t>(1, n_pos)),
                 1000 * std::sqrt(se_mapped / std::max<size_t>(1, n_pos)));
    }
    TexturedMesh mesh = r.mapper->build_mesh(TextureSource::kEnhanced);
    if (vertex_colours) {  // diagnostic: the mesh with its vertex colours only
      mesh.pages.clear();
      mesh.face_uvs.clear();
      mesh.face_page.clear();
    }
    fmt::print("  mesh {} vertices, {} triangles, {} atlas pages\n", mesh.num_vertices(), mesh.num_faces(),
               mesh.pages.size());
    std::vector<Pose> mapped_poses;
    for (const auto& p : r.trajectory) mapped_poses.push_back(p.T_world_cam);
    const MapSizeReport size = map_size_report(mesh, *ds, cam, r.frames, mapped_poses);
    // Views: every k-th frame (held out ones with --holdout).
    std::vector<size_t> views;
    std::vector<Pose> view_poses, view_depth_poses;
    std::vector<RollingShutter> view_rs;
    if (drift_mm > 0) fmt::print("  given poses: ground truth with a random-walk drift of {} mm/sqrt(s)\n", drift_mm);
    // Views at their poses in the map (with Mapping.refine_poses, as refined).
    for (size_t i = 0; i < std::min(ds->size(), frames); i += every)
      if (const auto T = pose_in_map(r, lookup, ds->stamp_s(i))) {
        views.push_back(i);
        view_poses.push_back(*T);
        view_rs.push_back(view_rolling_shutter(lookup, ds->stamp_s(i), cam, eval_rs_line_s));
        const auto Td = pose_in_map(r, lookup, ds->load(i).depth_stamp_s + depth_offset_s);
        view_depth_poses.push_back(Td ? *Td : *T);
      }
    const FidelityReport fid =
        evaluate_fidelity(mesh, *ds, cam, views, view_poses, colour_time_only ? std::vector<Pose>{} : view_depth_poses,
                          eval_rs_line_s != 0 ? view_rs : std::vector<RollingShutter>{});
    fmt::print("{}", format_map_eval(size, mesh_shape_report(mesh), fid));
    for (size_t k = 0; k < fid.views.size(); ++k) {
      const auto& v = fid.views[k];
      const RollingShutter m = view_rolling_shutter(lookup, ds->stamp_s(views[k]), cam, 1.0);
      fmt::print("    view {:>4}  coverage {:5.1f}%  psnr {:5.2f}  ssim {:.3f}  depth err {:.2f} cm  brightness real/rendered "
                 "{:.3f}  rotation {:4.0f} deg/s  speed {:.2f} m/s\n",
                 v.frame, 100 * v.coverage, v.psnr_db, v.ssim, v.median_depth_err_cm, v.brightness_ratio,
                 m.omega_cam_rad_s.norm() * 180 / M_PI, m.v_cam_m_s.norm());
    }
    if (!dump.empty() && dump_view < views.size()) {  // rendered | real | |difference| of one view, for inspection
      const size_t k = dump_view;
      const RenderResult rr = MeshRenderer(mesh).render(cam, view_poses[k], eval_rs_line_s != 0 ? view_rs[k] : RollingShutter{});
      const cv::Mat real = cam.undistort_image(ds->load(views[k]).color);
      cv::Mat diff;
      cv::absdiff(rr.color, real, diff);
      diff.setTo(cv::Scalar::all(0), rr.mask == 0);
      cv::Mat all;
      cv::hconcat(std::vector<cv::Mat>{rr.color, real, diff}, all);
      write_png(dump, all);
    }
    if (shift_test) {
      // Diagnostic: PSNR after the best whole-image shift of the render
      // (|dx|, |dy| <= 8 px): how much is misregistration of the view.
      const MeshRenderer rend(mesh);
      std::vector<double> p0, p1, sh;
      for (size_t k = 0; k < views.size(); ++k) {
        const RenderResult rr = rend.render(cam, view_poses[k], eval_rs_line_s != 0 ? view_rs[k] : RollingShutter{});
        const cv::Mat real = cam.undistort_image(ds->load(views[k]).color);
        double best = -1, at0 = 0;
        int bx = 0, by = 0;
        for (int dy = -8; dy <= 8; ++dy)
          for (int dx = -8; dx <= 8; ++dx) {
            double sse = 0;
            size_t n = 0;
            for (int y = 8; y < real.rows - 8; y += 2)
              for (int x = 8; x < real.cols - 8; x += 2) {
                if (!rr.mask.at<uint8_t>(y, x)) continue;
                const cv::Vec3b a = rr.color.at<cv::Vec3b>(y, x), b = real.at<cv::Vec3b>(y + dy, x + dx);
                if (b == cv::Vec3b(0, 0, 0)) continue;
                for (int c = 0; c < 3; ++c) sse += (double(a[c]) - b[c]) * (double(a[c]) - b[c]);
                n += 3;
              }
            const double ps = 10 * std::log10(255.0 * 255 / (sse / n));
            if (dx == 0 && dy == 0) at0 = ps;
            if (ps > best) { best = ps; bx = dx; by = dy; }
          }
        for (double sigma : {1.0, 2.0, 3.0}) {
          cv::Mat b;
          cv::GaussianBlur(rr.color, b, cv::Size(0, 0), sigma);
          cv::Mat m = rr.mask.clone();
          cv::erode(m, m, cv::Mat(), cv::Point(-1, -1), static_cast<int>(std::ceil(2 * sigma)));
          const cv::Mat inside = real != 0;
          std::vector<cv::Mat> ch;
          cv::split(inside, ch);
          m &= ch[0] | ch[1] | ch[2];
          cv::Mat rb;
          cv::GaussianBlur(real, rb, cv::Size(0, 0), sigma);
          fmt::print("      view {:>4} sigma {}: render blurred {:.2f} dB, both blurred {:.2f} dB, eroded-mask unblurred {:.2f} dB\n",
                     views[k], sigma, psnr(b, real, m), psnr(b, rb, m), psnr(rr.color, real, m));
        }
        p0.push_back(at0);
        p1.push_back(best);
        sh.push_back(std::hypot(bx, by));
        fmt::print("    shift test view {:>4}: {:.2f} dB at 0, {:.2f} dB at ({}, {})\n", views[k], at0, best, bx, by);
      }
      fmt::print("  shift test: median PSNR {:.2f} dB unshifted, {:.2f} dB at the best shift (median |shift| {:.1f} px)\n",
                 median(p0), median(p1), median(sh));
    }
    if (static_bound) {
      // Diagnostic: the best any static texture could do at these views.
      // Each covered pixel of view e is a surface point X (from the mesh's
      // rendered depth, or from the real depth); the colour that minimises
      // the squared error over the views is the mean of what the views that
      // see X (depth agreement within a tolerance) show at it. PSNR of view
      // e against that mean, over the points at least two views see, bounds
      // the PSNR of every texture on the mesh's geometry with these poses
      // (up to texel resolution, and to the median over views not being the
      // pooled error that the mean minimises).
      std::vector<cv::Mat> imgs(views.size()), rdep(views.size()), real_dep(views.size());
      std::vector<Pose> T_cam_world(views.size());
      const MeshRenderer geo(mesh);
      for (size_t k = 0; k < views.size(); ++k) {
        const RgbdFrame f = ds->load(views[k]);
        imgs[k] = cam.undistort_image(f.color);
        real_dep[k] = cam.undistort_image(f.depth_m);
        rdep[k] = geo.render(cam, view_poses[k]).depth_m;
        T_cam_world[k] = view_poses[k].inverse();
      }
      // The mesh's own surface point is the same point in every view that
      // renders it (any tolerance above pixel rounding gives the same
      // figure); with real depth, the tolerance decides which views count as
      // seeing the same point, so the bound is given at three.
      // PSNR of each view in `active` against the mean over the active views
      // that see its points (NaN for views not active or without points).
      auto bound_psnr = [&](const std::vector<cv::Mat>& dep, double tol, const std::vector<bool>& active,
                            std::vector<double>* frac) {
        std::vector<double> ps(views.size(), std::numeric_limits<double>::quiet_NaN());
        if (frac) frac->assign(views.size(), 0.0);
        for (size_t e = 0; e < views.size(); ++e) {
          if (!active[e]) continue;
          double sse = 0;
          size_t n = 0, all = 0;
          for (int y = 0; y < imgs[e].rows; y += 2)
            for (int x = 0; x < imgs[e].cols; x += 2) {
              const float z = dep[e].at<float>(y, x);
              if (!(std::isfinite(z) && z > 0.1f) || !std::isfinite(rdep[e].at<float>(y, x))) continue;  // covered pixels
              const cv::Vec3b ce = imgs[e].at<cv::Vec3b>(y, x);
              if (ce == cv::Vec3b(0, 0, 0)) continue;
              ++all;
              const Eigen::Vector3d X = view_poses[e] * cam.unproject_undistorted(Eigen::Vector2d(x, y), z);
              Eigen::Vector3d sum = Eigen::Vector3d::Zero();
              int seen = 0;
              for (size_t k = 0; k < views.size(); ++k) {
                if (!active[k]) continue;
                const Eigen::Vector3d pk = T_cam_world[k] * X;
                if (pk.z() < 0.1) continue;
                const Eigen::Vector2d q = cam.project_undistorted(pk);
                const int qx = static_cast<int>(std::lround(q.x())), qy = static_cast<int>(std::lround(q.y()));
                if (qx < 1 || qy < 1 || qx >= imgs[k].cols - 1 || qy >= imgs[k].rows - 1) continue;
                const float zk = dep[k].at<float>(qy, qx);
                if (!(std::isfinite(zk) && std::abs(zk - pk.z()) < tol + tol * pk.z())) continue;
                cv::Mat patch;
                cv::getRectSubPix(imgs[k], cv::Size(1, 1), cv::Point2f(float(q.x()), float(q.y())), patch, CV_32F);
                const cv::Vec3f c = patch.at<cv::Vec3f>(0, 0);
                if (c[0] + c[1] + c[2] < 1) continue;  // the undistorted image's empty border
                sum += Eigen::Vector3d(c[0], c[1], c[2]);
                ++seen;
              }
              if (seen < 2) continue;
              const Eigen::Vector3d m = sum / seen;
              for (int c = 0; c < 3; ++c) sse += (m[c] - ce[c]) * (m[c] - ce[c]);
              n += 3;
            }
          if (n == 0) continue;
          ps[e] = 10 * std::log10(255.0 * 255 / (sse / n));
          if (frac) (*frac)[e] = 3.0 * all > 0 ? double(n) / (3.0 * all) : 0.0;
        }
        return ps;
      };
      auto finite = [](const std::vector<double>& v) {
        std::vector<double> o;
        for (double x : v)
          if (std::isfinite(x)) o.push_back(x);
        return o;
      };
      const std::pair<int, double> runs[] = {{0, 0.02}, {1, 0.01}, {1, 0.02}, {1, 0.05}};
      const std::vector<bool> all_views(views.size(), true);
      std::vector<std::vector<double>> per_view;
      for (const auto& [src, tol] : runs) {
        const std::vector<cv::Mat>& dep = src == 0 ? rdep : real_dep;
        std::vector<double> frac;
        const std::vector<double> ps = bound_psnr(dep, tol, all_views, &frac);
        per_view.push_back(ps);
        fmt::print("  static bound ({}, same point within {:.0f} cm + {:.0f}%): median PSNR {:.2f} dB over the points >= 2 "
                   "views see ({:.0f}% of covered pixels)\n",
                   src == 0 ? "mesh geometry" : "real depth", 100 * tol, 100 * tol, median(finite(ps)), 100 * median(frac));
      }
      fmt::print("    view   our mesh   bound: mesh geometry, real depth 1 / 2 / 5 cm\n");
      for (size_t e = 0; e < views.size(); ++e)
        fmt::print("    {:>4}   {:6.2f}   {:6.2f}   {:6.2f}   {:6.2f}   {:6.2f} dB\n", views[e], fid.views[e].psnr_db,
                   per_view[0][e], per_view[1][e], per_view[2][e], per_view[3][e]);
      // A median of P dB needs half the views at P dB or more each, and a
      // texture may favour those views. Greedy search for the half that
      // agrees best: drop the worst view under the mean over the remaining
      // views, recompute, until half are left; the worst of that half is
      // what such a tailored texture gives as the median.
      for (const auto& [src, tol] : {std::pair<int, double>{0, 0.02}, std::pair<int, double>{1, 0.02}}) {
        const std::vector<cv::Mat>& dep = src == 0 ? rdep : real_dep;
        std::vector<bool> active = all_views;
        size_t left = views.size();
        std::vector<double> ps = bound_psnr(dep, tol, active, nullptr);
        while (left > (views.size() + 1) / 2) {
          size_t worst = views.size();
          for (size_t e = 0; e < views.size(); ++e)
            if (active[e] && (worst == views.size() || !(ps[e] >= ps[worst]))) worst = e;
          active[worst] = false;
          --left;
          ps = bound_psnr(dep, tol, active, nullptr);
        }
        const std::vector<double> kept = finite(ps);
        std::string which;
        for (size_t e = 0; e < views.size(); ++e)
          if (active[e]) which += fmt::format(" {}", views[e]);
        fmt::print("  static bound for the best-agreeing half ({}, 2 cm): {} views, worst {:.2f} dB, median {:.2f} dB; views{}\n",
                   src == 0 ? "mesh geometry" : "real depth", kept.size(),
                   kept.empty() ? 0.0 : *std::min_element(kept.begin(), kept.end()), median(kept), which);
      }
    }
    if (age_test) {
      // Diagnostic: error by how far in time a pixel's face was made from the
      // view (faces are numbered in creation order).
      std::vector<int> face_frame;
      for (const auto& st : r.stats) face_frame.insert(face_frame.end(), st.kept, st.frame);
      const MeshRenderer rend(mesh);
      const int edges[] = {0, 3, 10, 25, 50, 100000};
      std::vector<double> sse(5, 0), cnt(5, 0), dcnt(5, 0), dsum(5, 0);
      // By depth agreement: |rendered - real| < 3 cm, 3-10 cm, > 10 cm, no real depth.
      std::vector<double> gsse(4, 0), gcnt(4, 0);
      for (size_t k = 0; k < views.size(); ++k) {
        const RenderResult rr = rend.render(cam, view_poses[k], eval_rs_line_s != 0 ? view_rs[k] : RollingShutter{});
        const RgbdFrame f = ds->load(views[k]);
        const cv::Mat real = cam.undistort_image(f.color), depth = cam.undistort_image(f.depth_m);
        for (int y = 0; y < real.rows; ++y)
          for (int x = 0; x < real.cols; ++x) {
            const int fid = rr.face_id.at<int>(y, x);
            if (fid < 0) continue;
            const cv::Vec3b a = rr.color.at<cv::Vec3b>(y, x), b = real.at<cv::Vec3b>(y, x);
            if (b == cv::Vec3b(0, 0, 0)) continue;
            const int age = std::abs(face_frame[fid] - static_cast<int>(views[k]));
            int bk = 0;
            while (age >= edges[bk + 1]) ++bk;
            for (int c = 0; c < 3; ++c) sse[bk] += (double(a[c]) - b[c]) * (double(a[c]) - b[c]);
            cnt[bk] += 3;
            const float d = depth.at<float>(y, x);
            {
              const double e = std::isfinite(d) && d > 0.1f ? std::abs(d - rr.depth_m.at<float>(y, x)) : -1.0;
              const int g = e < 0 ? 3 : (e < 0.03 ? 0 : (e < 0.10 ? 1 : 2));
              for (int c = 0; c < 3; ++c) gsse[g] += (double(a[c]) - b[c]) * (double(a[c]) - b[c]);
              gcnt[g] += 3;
            }
            if (std::isfinite(d) && d > 0.1f) {
              dsum[bk] += std::abs(d - rr.depth_m.at<float>(y, x)) > 0.03 ? 1 : 0;
              dcnt[bk] += 1;
            }
          }
      }
      double all = 0;
      for (double c : cnt) all += c;
      for (int b = 0; b < 5; ++b)
        fmt::print("  age test: faces made {:>3}-{:<6} frames from the view: {:5.1f}% of covered pixels, pooled PSNR "
                   "{:.2f} dB, depth off > 3 cm {:.1f}%\n",
                   edges[b], edges[b + 1], 100 * cnt[b] / all, 10 * std::log10(255.0 * 255 / (sse[b] / cnt[b])),
                   100 * dsum[b] / dcnt[b]);
      {
        // Squared error by pixel error size: is the loss a few gross pixels or all of them?
        std::vector<double> hs(6, 0), hc(6, 0);
        const double lim[] = {10, 20, 40, 80, 160, 1e9};
        size_t black = 0, total = 0;
        for (size_t k = 0; k < views.size(); ++k) {
          const RenderResult rr = rend.render(cam, view_poses[k], eval_rs_line_s != 0 ? view_rs[k] : RollingShutter{});
          const cv::Mat real = cam.undistort_image(ds->load(views[k]).color);
          for (int y = 0; y < real.rows; ++y)
            for (int x = 0; x < real.cols; ++x) {
              if (!rr.mask.at<uint8_t>(y, x)) continue;
              const cv::Vec3b a = rr.color.at<cv::Vec3b>(y, x), b = real.at<cv::Vec3b>(y, x);
              if (b == cv::Vec3b(0, 0, 0)) continue;
              ++total;
              if (a == cv::Vec3b(0, 0, 0)) ++black;
              double e2 = 0;
              for (int c = 0; c < 3; ++c) e2 += (double(a[c]) - b[c]) * (double(a[c]) - b[c]);
              const double e = std::sqrt(e2 / 3);
              int bk = 0;
              while (e >= lim[bk]) ++bk;
              hs[bk] += e2;
              hc[bk] += 1;
            }
        }
        double ssum = 0;
        for (double v : hs) ssum += v;
        for (int b = 0; b < 6; ++b)
          fmt::print("  error test: rms pixel error < {:>4}: {:5.1f}% of pixels, {:5.1f}% of squared error\n", lim[b],
                     100 * hc[b] / total, 100 * hs[b] / ssum);
        fmt::print("  error test: rendered pure black {:.2f}% of covered pixels\n", 100.0 * black / total);
      }
      const char* gname[] = {"depth within 3 cm", "depth off 3-10 cm", "depth off > 10 cm", "no real depth"};
      double gsum = 0;
      for (double v : gsse) gsum += v;
      for (int g = 0; g < 4; ++g)
        fmt::print("  depth test: {:<18} {:5.1f}% of covered pixels, {:5.1f}% of squared error, pooled PSNR {:.2f} dB\n",
                   gname[g], 100 * gcnt[g] / all, 100 * gsse[g] / gsum, 10 * std::log10(255.0 * 255 / (gsse[g] / gcnt[g])));
    }
    fmt::print("  views: {}\n", holdout ? "held out (never mapped)" : "mapped frames");
  } catch (const std::exception& e) {
    std::cerr << "mapping_bench: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
