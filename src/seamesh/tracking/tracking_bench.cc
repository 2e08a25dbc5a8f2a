// End-to-end tracking benchmark: prints the figures of issue 4 for a dataset.
//   tracking_bench DATASET [SETTINGS.yaml] [--realtime] [--verbose] [--degrade] [--reverse]
// --reverse plays the frames backwards (stamps negated, ground truth too): a
// falsification probe for time-dependent models, since a rolling shutter read
// top to bottom is read bottom to top in reversed time (the line delay flips sign).
// Without a settings file the TUM fr1 camera is used. Prints median tracking
// time per frame (ORB included), amortised local mapping time, ATE RMSE (SE(3)
// alignment, evo's 0.01 s association) of the keyframe-relative trajectory and
// of the online per-frame poses, lost frames, keyframes, peak RSS, and the ORB
// extractor against cv::ORB (time, grid coverage).
#include <sys/resource.h>

#include <algorithm>
#include <numeric>
#include <cstdio>
#include <cstring>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/core/timer.h"
#include "seamesh/eval/ate.h"
#include "seamesh/io/dataset.h"
#include "seamesh/tracking/orb_extractor.h"
#include "seamesh/tracking/tracker.h"

namespace {
const char* kTumFr1 = R"(%YAML:1.0
Camera.fx: 517.306408
Camera.fy: 516.469215
Camera.cx: 318.643040
Camera.cy: 255.313989
Camera.k1: 0.262383
Camera.k2: -0.953104
Camera.p1: -0.005358
Camera.p2: 0.002628
Camera.k3: 1.163314
Camera.width: 640
Camera.height: 480
Camera.bf: 40.0
ThDepth: 40.0
DepthMapFactor: 5000.0
ORBextractor.nFeatures: 1000
ORBextractor.scaleFactor: 1.2
ORBextractor.nLevels: 8
ORBextractor.iniThFAST: 20
ORBextractor.minThFAST: 7
Tracking.rolling_shutter_line_s: 3.0e-5
)";
// Tracking.rolling_shutter_line_s above is the Kinect v1 colour camera's row
// delay (14 ms readout over 480 rows), estimated on tum_fr1_rpy_150 by
// scanning the readout with the sign checked: ATE median over nFeatures
// 900/1000/1100 was 0.026 m at 0, 0.019 at 2e-5, 0.013 at 3e-5, 0.020 at
// 4e-5, 0.023 at 6e-5, and 0.044 at -3e-5 (rows read bottom-up). Pass a
// settings file without the key for the global-shutter figures.

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}
}  // namespace

int main(int argc, char** argv) {
  using namespace seamesh;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s DATASET [SETTINGS.yaml] [--realtime]\n", argv[0]);
    return 1;
  }
  bool realtime = false, verbose = false, degrade = false, reverse = false;
  std::string settings_path;
  for (int i = 2; i < argc; ++i) {
    if (std::strcmp(argv[i], "--realtime") == 0) realtime = true;
    else if (std::strcmp(argv[i], "--verbose") == 0) verbose = true;
    else if (std::strcmp(argv[i], "--degrade") == 0) degrade = true;
    else if (std::strcmp(argv[i], "--reverse") == 0) reverse = true;
    else settings_path = argv[i];
  }
  try {
    const Settings s = settings_path.empty() ? Settings::from_string(kTumFr1, "<tum_fr1 built-in>") : Settings::load(settings_path);
    const PinholeCamera cam = read_camera(s);
    const TrackingOptions opt = read_tracking_options(s);
    auto ds = open_dataset(argv[1], read_dataset_options(s));
    // Frames are streamed from disk (reads are outside the timed track()), so
    // the peak RSS is the tracker's plus one frame.
    const size_t n_frames = ds->size();

    // ORB extractor against cv::ORB.
    {
      tracking::OrbExtractor ours(opt.orb);
      auto cvorb = cv::ORB::create(opt.orb.n_features, static_cast<float>(opt.orb.scale_factor), opt.orb.n_levels, 19, 0,
                                   2, cv::ORB::HARRIS_SCORE, 31, opt.orb.ini_th_fast);
      std::vector<double> t_ours, t_cv, cov_ours, cov_cv;
      std::vector<double> n_ours, n_cv, m_ours, m_cv;
      auto good_matches = [](const cv::Mat& a, const cv::Mat& b) {
        cv::BFMatcher bf(cv::NORM_HAMMING, true);
        std::vector<cv::DMatch> m;
        if (!a.empty() && !b.empty()) bf.match(a, b, m);
        return static_cast<double>(std::count_if(m.begin(), m.end(), [](const cv::DMatch& d) { return d.distance < 50; }));
      };
      for (size_t i = 0; i < n_frames; i += 5) {
        cv::Mat g;
        cv::cvtColor(ds->load(i).color, g, cv::COLOR_BGR2GRAY);
        std::vector<cv::KeyPoint> k1, k2;
        cv::Mat d1, d2;
        Stopwatch a;
        ours.extract(g, k1, d1);
        t_ours.push_back(a.elapsed_ms());
        Stopwatch b;
        cvorb->detectAndCompute(g, cv::noArray(), k2, d2);
        t_cv.push_back(b.elapsed_ms());
        cov_ours.push_back(tracking::grid_coverage(k1, g.size(), 16, 12));
        cov_cv.push_back(tracking::grid_coverage(k2, g.size(), 16, 12));
        if (i + 1 < n_frames) {
          cv::Mat g2;
          cv::cvtColor(ds->load(i + 1).color, g2, cv::COLOR_BGR2GRAY);
          std::vector<cv::KeyPoint> k3, k4;
          cv::Mat d3, d4;
          ours.extract(g2, k3, d3);
          cvorb->detectAndCompute(g2, cv::noArray(), k4, d4);
          m_ours.push_back(good_matches(d1, d3));
          m_cv.push_back(good_matches(d2, d4));
        }
        n_ours.push_back(k1.size());
        n_cv.push_back(k2.size());
      }
      std::printf("orb: consecutive-frame cross-checked matches (Hamming < 50): seamesh %.0f, cv::ORB %.0f\n", median(m_ours), median(m_cv));
      std::printf("orb: seamesh %.2f ms median, %.0f kps, coverage %.3f of 16x12 cells | cv::ORB %.2f ms, %.0f kps, coverage %.3f\n",
                  median(t_ours), median(n_ours), median(cov_ours), median(t_cv), median(n_cv), median(cov_cv));
    }

    Tracker tracker(cam, opt, realtime);
    std::vector<double> track_ms, orb_ms, track_cpu;
    double lm_cpu = 0;
    double lm_total = 0;
    int lost = 0, not_ok = 0, kfs = 0;
    Trajectory online;
    std::vector<TrackResult> results;
    Stopwatch wall;
    for (size_t i = 0; i < n_frames; ++i) {
      RgbdFrame f = ds->load(reverse ? n_frames - 1 - i : i);
      if (reverse) {
        f.stamp_s = -f.stamp_s;
        f.depth_stamp_s = -f.depth_stamp_s;
      }
      if (degrade) {
        // A crude underwater look: contrast down to 35 %, a blue-green veil,
        // blur and sensor noise (a robustness probe, not a physical model).
        cv::Mat c;
        f.color.convertTo(c, CV_32FC3, 0.35);
        c += cv::Scalar(90, 70, 15);
        cv::GaussianBlur(c, c, cv::Size(5, 5), 1.2);
        cv::Mat noise(c.size(), CV_32FC3);
        cv::randn(noise, 0, 2.0);
        c += noise;
        c.convertTo(f.color, CV_8UC3);
      }
      const TrackResult r = tracker.track(f);
      track_ms.push_back(r.track_ms);
      orb_ms.push_back(r.orb_ms);
      track_cpu.push_back(r.track_cpu_ms);
      lm_cpu += r.local_mapping_cpu_ms;
      lm_total += r.local_mapping_ms;
      if (r.state != TrackingState::kOk) {
        ++not_ok;
        if (r.state == TrackingState::kLost || r.state == TrackingState::kRecentlyLost) ++lost;
        std::printf("frame %d: %s %s\n", f.index, to_string(r.state), r.reason.c_str());
      }
      if (r.new_keyframe) ++kfs;
      results.push_back(r);
      if (r.T_world_cam) online.push_back({f.stamp_s, *r.T_world_cam});
    }
    tracker.shutdown();
    const double wall_ms = wall.elapsed_ms();
    {
      const auto g = tracker.global_ba_stats();
      std::printf("global BA: %d keyframes, %d points, %d observations, %d outliers, mean inlier chi2 %.3f, %.0f ms\n",
                  g.keyframes, g.points, g.observations, g.outliers, g.mean_chi2_after, g.solve_ms);
    }
    std::printf("frames %zu, not tracked %d (lost %d), keyframes made %d, live %d, map points %zu\n", n_frames,
                not_ok, lost, kfs, tracker.num_keyframes(), tracker.num_map_points());
    std::printf("tracking: median ORB + frame set-up %.2f ms\n", median(orb_ms));
    std::printf("tracking: median %.2f ms/frame (ORB included), mean %.2f; local mapping amortised %.2f ms/frame; wall %.1f ms/frame (%s)\n",
                median(track_ms), std::accumulate(track_ms.begin(), track_ms.end(), 0.0) / track_ms.size(),
                lm_total / n_frames, wall_ms / n_frames, realtime ? "real-time mode" : "sequential mode");
    std::printf("tracking CPU time: median %.2f ms/frame (ORB included); local mapping amortised %.2f ms/frame\n",
                median(track_cpu), lm_cpu / n_frames);
    {
      const auto lm = tracker.local_mapping_totals();
      std::printf("local mapping totals over %d keyframes (ms): prepare %.0f, point culling %.0f, triangulation %.0f (%d points), fusion %.0f (%d), BA %.0f (%d obs), kf culling %.0f (%d culled)\n",
                  kfs, lm.prepare_ms, lm.cull_ms, lm.triangulate_ms, lm.new_points, lm.fuse_ms, lm.fused, lm.ba_ms,
                  lm.ba.observations, lm.kf_cull_ms, lm.culled_keyframes);
      const double n = std::max(1, lm.ba_runs);
      std::printf("local BA per keyframe (mean over %d): %.1f local + %.1f fixed keyframes, %.0f points, %.0f observations, %.1f iterations, %.1f outliers removed; ms: solve %.1f = set-up %.1f + evaluation %.1f + linear solver %.1f + rest\n",
                  lm.ba_runs, lm.ba.local_keyframes / n, lm.ba.fixed_keyframes / n, lm.ba.points / n, lm.ba.observations / n,
                  lm.ba.iterations / n, lm.ba.outliers_removed / n, lm.ba.solve_ms / n, lm.ba.setup_ms / n,
                  lm.ba.evaluate_ms / n, lm.ba.linear_ms / n);
    }
    auto gt = ds->ground_truth();
    if (gt && reverse) {
      std::reverse(gt->begin(), gt->end());
      for (auto& p : *gt) p.stamp_s = -p.stamp_s;
    }
    if (gt) {
      AteOptions ao;
      const AteResult a = compute_ate(tracker.trajectory(), *gt, ao);
      const AteResult b = compute_ate(online, *gt, ao);
      const AteResult c = compute_ate(tracker.keyframe_trajectory(), *gt, ao);
      if (verbose)
        for (size_t k = 0; k < a.pairs.size(); ++k) {
          const TrackResult& r = results[a.pairs[k].first];
          std::printf("  frame %zu err %.4f feats %d matches %d inliers %d kf %d ms %.1f\n", a.pairs[k].first,
                      a.errors[k], r.features, r.matches, r.inliers, r.keyframe_id, r.track_ms);
        }
      std::printf("ATE RMSE (SE3, 0.01 s): trajectory %.4f m (%zu poses), online %.4f m, keyframes %.4f m (%zu)\n",
                  a.stats.rmse, a.matched, b.stats.rmse, c.stats.rmse, c.matched);
    }
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    std::printf("peak RSS %.1f MiB (frames streamed, %zu frames)\n", ru.ru_maxrss / 1024.0, n_frames);
  } catch (const seamesh::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
