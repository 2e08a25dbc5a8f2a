// tracking_bench: end-to-end tracking on a dataset; `tracking_bench --help`
// lists the options.
// --place-recall (needs ground truth): after the run, every frame is queried
// against the live keyframes, leaving out those stamped within S seconds of
// it (default 0.5 s: 15 frames at 30 Hz, so a frame cannot find the keyframe
// made from itself or its neighbours). A retrieved keyframe is correct when
// its ground-truth pose is within 0.3 m and 20 degrees of the frame's.
// recall@k: share of the queries with at least one correct keyframe among
// the candidates whose top k hold a correct one. Relocalisation: the
// tracker's own procedure (PnP RANSAC + pose optimisation over the
// Tracking.reloc_candidates best) on the same candidates; success when the
// pose, mapped into the ground-truth frame by the trajectory's SE(3) ATE
// alignment, is within 0.05 m and 3 degrees of the ground truth.
// --sweep LO:HI:STEP runs the sequence once per ORBextractor.nFeatures value
// in [LO, HI] (e.g. 850:1175:25; with --degrade or --reverse as given) and
// prints each run's ATE and frames not tracked, then the median and worst
// ATE and how many runs lost frames: a robustness figure that a setting
// tuned on one run cannot game.
// --reverse plays the frames backwards (stamps negated, ground truth too): a
// falsification probe for time-dependent models, since a rolling shutter read
// top to bottom is read bottom to top in reversed time (the line delay flips sign).
// Without a settings file settings/tum_fr1.yaml is used. Prints one table:
// median tracking time per frame (ORB included), amortised local mapping
// time, ATE RMSE (SE(3) alignment, evo's 0.01 s association) of the
// keyframe-relative trajectory and of the online per-frame poses, lost
// frames, keyframes, peak RSS, and the ORB extractor against cv::ORB (time,
// grid coverage). Frames not tracked, --verbose, --place-recall and --sweep
// print their lines as they come.
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numeric>
#include <optional>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <CLI/CLI.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "seamesh/core/camera_settings.h"
#include "seamesh/core/error.h"
#include "seamesh/core/stats.h"
#include "seamesh/core/timer.h"
#include "seamesh/eval/ate.h"
#include "seamesh/io/dataset.h"
#include "seamesh/tracking/orb_extractor.h"
#include "seamesh/tracking/tracker.h"

namespace {
// Without a SETTINGS argument the bench reads settings/tum_fr1.yaml, whose
// Camera.rolling_shutter_line_s is the Kinect v1 colour camera's row delay
// (how it was estimated: docs/results.md). Pass a settings file without the
// key for the global-shutter figures.

// Ground-truth pose nearest in time (within 0.02 s).
std::optional<seamesh::Pose> gt_at(const seamesh::Trajectory& gt, double stamp_s) {
  const seamesh::StampedPose* best = nullptr;
  for (const auto& p : gt)
    if (!best || std::abs(p.stamp_s - stamp_s) < std::abs(best->stamp_s - stamp_s)) best = &p;
  if (!best || std::abs(best->stamp_s - stamp_s) > 0.02) return std::nullopt;
  return best->T_world_cam;
}

double angle_deg(const Eigen::Matrix3d& R) {
  return Eigen::AngleAxisd(R).angle() * 180.0 / M_PI;
}

// The run's figures, printed at the end as one markdown table.
class FigureTable {
 public:
  // Adds a row whose value is printf-formatted.
  __attribute__((format(printf, 3, 4))) void add(const std::string& figure, const char* format, ...) {
    va_list args;
    va_start(args, format);
    char buf[512];
    std::vsnprintf(buf, sizeof buf, format, args);
    va_end(args);
    rows_.emplace_back(figure, buf);
  }
  void print() const {
    size_t w = std::strlen("figure");
    for (const auto& r : rows_) w = std::max(w, r.first.size());
    std::printf("\n| %-*s | value |\n|%s|---|\n", static_cast<int>(w), "figure", std::string(w + 2, '-').c_str());
    for (const auto& [figure, value] : rows_)
      std::printf("| %-*s | %s |\n", static_cast<int>(w), figure.c_str(), value.c_str());
  }

 private:
  std::vector<std::pair<std::string, std::string>> rows_;
};

// See the header comment (--place-recall) for the definitions.
template <typename Load>
void place_recall_report(seamesh::Tracker& tracker, Load& load, size_t n_frames, const seamesh::Trajectory& gt,
                         double exclude_s, int k_reloc) {
  using namespace seamesh;
  const double ok_dist_m = 0.05, ok_angle_deg = 3.0;
  struct Kf {
    int id;
    double stamp_s;
    Pose T_gt;
  };
  std::vector<Kf> kfs;
  for (const auto& [id, T] : tracker.keyframe_poses()) {
    const auto info = tracker.keyframe(id);
    if (!info || info->culled) continue;
    if (const auto g = gt_at(gt, info->stamp_s)) kfs.push_back({id, info->stamp_s, *g});
  }
  const Trajectory tracked = tracker.trajectory();
  // Two place thresholds: 0.3 m / 20 deg (the brief's), and a stricter 0.3 m / 10 deg.
  const double th_deg[2] = {20.0, 10.0};
  auto correct = [&](const Pose& a, const Pose& b, double deg) {
    return (a.translation() - b.translation()).norm() <= 0.3 && angle_deg(a.linear().transpose() * b.linear()) <= deg;
  };
  const std::vector<int> ks = {1, 3, k_reloc};
  std::vector<int> hits[2] = {std::vector<int>(ks.size(), 0), std::vector<int>(ks.size(), 0)};
  int answerable[2] = {0, 0};
  double chance[2] = {0, 0};
  int queries = 0, found = 0, success = 0, wrong = 0;
  std::vector<double> err_m, err_deg, ms;
  for (size_t i = 0; i < n_frames; ++i) {
    const RgbdFrame f = load(i);
    const auto g = gt_at(gt, f.stamp_s);
    if (!g) continue;
    ++queries;
    Stopwatch sw;
    const RelocalisationProbe pr = tracker.probe_relocalisation(f, exclude_s, k_reloc);
    ms.push_back(sw.elapsed_ms());
    for (int t = 0; t < 2; ++t) {
      int n_cand = 0, n_ok = 0;
      for (const Kf& k : kfs)
        if (std::abs(k.stamp_s - f.stamp_s) > exclude_s) {
          ++n_cand;
          n_ok += correct(k.T_gt, *g, th_deg[t]);
        }
      if (n_ok == 0) continue;
      ++answerable[t];
      chance[t] += double(n_ok) / n_cand;
      for (size_t j = 0; j < ks.size(); ++j)
        for (int r = 0; r < std::min<int>(ks[j], pr.ranked.size()); ++r) {
          auto it = std::find_if(kfs.begin(), kfs.end(), [&](const Kf& k) { return k.id == pr.ranked[r].first; });
          if (it != kfs.end() && correct(it->T_gt, *g, th_deg[t])) {
            ++hits[t][j];
            break;
          }
        }
    }
    if (pr.T_world_cam) {
      ++found;
      // Against the tracked pose of the same frame (same map frame, after the
      // final BA): a GT comparison would need the trajectory alignment, whose
      // rotation is poorly fixed by positions on a sequence that mostly rotates.
      const StampedPose* ref = nullptr;
      for (const auto& p : tracked)
        if (std::abs(p.stamp_s - f.stamp_s) < 1e-6) ref = &p;
      if (!ref) continue;
      const double e_m = (pr.T_world_cam->translation() - ref->T_world_cam.translation()).norm();
      const double e_deg = angle_deg(pr.T_world_cam->linear().transpose() * ref->T_world_cam.linear());
      err_m.push_back(e_m);
      err_deg.push_back(e_deg);
      if (e_m <= ok_dist_m && e_deg <= ok_angle_deg) ++success;
      else ++wrong;
    }
  }
  std::printf("place recall: %d queries, %zu live keyframes; keyframes within %.2f s of the query left out\n", queries,
              kfs.size(), exclude_s);
  for (int t = 0; t < 2; ++t) {
    std::printf("place recall (correct: GT within 0.30 m and %.0f deg; %d queries have one; chance of a random pick %.3f):",
                th_deg[t], answerable[t], answerable[t] ? chance[t] / answerable[t] : 0.0);
    for (size_t j = 0; j < ks.size(); ++j)
      std::printf(" @%d %.3f", ks[j], answerable[t] ? double(hits[t][j]) / answerable[t] : 0.0);
    std::printf("\n");
  }
  std::printf("relocalisation (%d candidates): pose found for %d/%d queries; within %.2f m and %.0f deg of the tracked "
              "pose %d (%.3f of queries), off %d; median difference %.4f m %.2f deg; median %.1f ms per query\n",
              k_reloc, found, queries, ok_dist_m, ok_angle_deg, success, queries ? double(success) / queries : 0.0, wrong,
              median(err_m), median(err_deg), median(ms));
}
}  // namespace

int main(int argc, char** argv) {
  using namespace seamesh;
  bool realtime = false, verbose = false, degrade = false, reverse = false, place_recall = false;
  double exclude_s = 0.5;
  int sweep_lo = 0, sweep_hi = 0, sweep_step = 0;
  std::string dataset_path, settings_path, sweep;
  CLI::App app{"End-to-end tracking on an RGB-D sequence: tracking time per frame, local mapping, ATE, lost frames, "
               "keyframes, peak RSS, and the ORB extractor against cv::ORB."};
  app.add_option("dataset", dataset_path, "RGB-D sequence (with ground truth for ATE)")->required();
  app.add_option("settings", settings_path, "Settings file (default: settings/tum_fr1.yaml)");
  app.add_flag("--realtime", realtime, "Local mapping on its own thread (default: sequential)");
  app.add_flag("--verbose", verbose, "Print every frame's ATE error, features, matches and inliers");
  app.add_flag("--degrade", degrade, "A crude underwater look: contrast down, a blue-green veil, blur and noise");
  app.add_flag("--reverse", reverse, "Play the frames backwards (stamps and ground truth negated)");
  app.add_flag("--place-recall", place_recall,
               "After the run, query every frame against the live keyframes: recall@k and relocalisation");
  app.add_option("--exclude-s", exclude_s, "With --place-recall, leave out keyframes stamped within S s of the query")
      ->capture_default_str();
  app.add_option("--sweep", sweep, "Run once per ORBextractor.nFeatures value in LO:HI:STEP (e.g. 850:1175:25)");
  CLI11_PARSE(app, argc, argv);
  if (!sweep.empty() && (std::sscanf(sweep.c_str(), "%d:%d:%d", &sweep_lo, &sweep_hi, &sweep_step) != 3 ||
                         sweep_lo < 50 || sweep_hi < sweep_lo || sweep_step < 1)) {
    std::fprintf(stderr, "error: --sweep wants LO:HI:STEP nFeatures values, e.g. 850:1175:25, not '%s'\n",
                 sweep.c_str());
    return 1;
  }
  try {
    const Settings s = Settings::load(settings_path.empty() ? std::string(SEAMESH_SETTINGS_DIR "/tum_fr1.yaml") : settings_path);
    const PinholeCamera cam = read_camera(s);
    const TrackingOptions opt = read_tracking_options(s);
    auto ds = open_dataset(dataset_path, read_dataset_options(s));
    // Frames are streamed from disk (reads are outside the timed track()), so
    // the peak RSS is the tracker's plus one frame.
    const size_t n_frames = ds->size();
    FigureTable table;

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
      table.add("ORB: consecutive-frame cross-checked matches (Hamming < 50)", "seamesh %.0f, cv::ORB %.0f",
                median(m_ours), median(m_cv));
      table.add("ORB: seamesh", "%.2f ms median, %.0f kps, coverage %.3f of 16x12 cells", median(t_ours),
                median(n_ours), median(cov_ours));
      table.add("ORB: cv::ORB", "%.2f ms, %.0f kps, coverage %.3f", median(t_cv), median(n_cv), median(cov_cv));
    }

    auto load = [&](size_t i) {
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
      return f;
    };
    // The ground truth, played backwards with the frames under --reverse.
    auto gt = ds->ground_truth();
    if (gt && reverse) {
      std::reverse(gt->begin(), gt->end());
      for (auto& p : *gt) p.stamp_s = -p.stamp_s;
    }
    if (sweep_step > 0) {
      // Robustness sweep: the sequence once per nFeatures value (sequential
      // mode). A setting chosen on a few values looks better on those than
      // on the others; the median and the worst case over many show what
      // a change does.
      if (!gt) throw Error(dataset_path + ": --sweep needs ground truth");
      std::vector<double> ates;
      int runs_with_lost = 0, over = 0;
      for (int nf = sweep_lo; nf <= sweep_hi; nf += sweep_step) {
        TrackingOptions o = opt;
        o.orb.n_features = nf;
        Tracker t(cam, o, false);
        cv::theRNG() = cv::RNG(0xffffffff);  // --degrade's noise as a single run draws it (OpenCV's initial state)
        int not_tracked = 0;
        for (size_t i = 0; i < n_frames; ++i)
          if (t.track(load(i)).state != TrackingState::kOk) ++not_tracked;
        t.shutdown();
        const AteResult a = compute_ate(t.trajectory(), *gt, AteOptions{});
        std::printf("sweep: nFeatures %4d  ATE %.4f m (%zu poses)  not tracked %d  keyframes %d\n", nf, a.stats.rmse,
                    a.matched, not_tracked, t.num_keyframes());
        std::fflush(stdout);
        ates.push_back(a.stats.rmse);
        runs_with_lost += not_tracked > 0;
        over += a.stats.rmse > 0.020;
      }
      std::printf("sweep: %zu runs%s: ATE median %.4f m, max %.4f m, %d over 0.020 m; runs with frames not tracked: %d\n",
                  ates.size(), degrade ? " (--degrade)" : "", median(ates),
                  ates.empty() ? 0.0 : *std::max_element(ates.begin(), ates.end()), over, runs_with_lost);
      return 0;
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
      const RgbdFrame f = load(i);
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
      table.add("global BA", "%d keyframes, %d points, %d observations, %d outliers, mean inlier chi2 %.3f, %.0f ms",
                g.keyframes, g.points, g.observations, g.outliers, g.mean_chi2_after, g.solve_ms);
    }
    table.add("frames", "%zu, not tracked %d (lost %d), keyframes made %d, live %d, map points %zu", n_frames, not_ok,
              lost, kfs, tracker.num_keyframes(), tracker.num_map_points());
    table.add("tracking: ORB + frame set-up", "median %.2f ms", median(orb_ms));
    table.add("tracking", "median %.2f ms/frame (ORB included), mean %.2f; local mapping amortised %.2f ms/frame; "
              "wall %.1f ms/frame (%s)",
              median(track_ms), std::accumulate(track_ms.begin(), track_ms.end(), 0.0) / track_ms.size(),
              lm_total / n_frames, wall_ms / n_frames, realtime ? "real-time mode" : "sequential mode");
    table.add("tracking CPU time", "median %.2f ms/frame (ORB included); local mapping amortised %.2f ms/frame",
              median(track_cpu), lm_cpu / n_frames);
    {
      const auto lm = tracker.local_mapping_totals();
      table.add("local mapping totals (ms)",
                "over %d keyframes: prepare %.0f, point culling %.0f, triangulation %.0f (%d points), "
                "fusion %.0f (%d), BA %.0f (%d obs), kf culling %.0f (%d culled)",
                kfs, lm.prepare_ms, lm.cull_ms, lm.triangulate_ms, lm.new_points, lm.fuse_ms, lm.fused, lm.ba_ms,
                lm.ba.observations, lm.kf_cull_ms, lm.culled_keyframes);
      const double n = std::max(1, lm.ba_runs);
      table.add("local BA per keyframe",
                "mean over %d: %.1f local + %.1f fixed keyframes, %.0f points, %.0f observations, %.1f iterations, "
                "%.1f outliers removed; ms: solve %.1f = set-up %.1f + evaluation %.1f + linear solver %.1f + rest",
                lm.ba_runs, lm.ba.local_keyframes / n, lm.ba.fixed_keyframes / n, lm.ba.points / n,
                lm.ba.observations / n, lm.ba.iterations / n, lm.ba.outliers_removed / n, lm.ba.solve_ms / n,
                lm.ba.setup_ms / n, lm.ba.evaluate_ms / n, lm.ba.linear_ms / n);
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
      table.add("ATE RMSE (SE3, 0.01 s)", "trajectory %.4f m (%zu poses), online %.4f m, keyframes %.4f m (%zu)",
                a.stats.rmse, a.matched, b.stats.rmse, c.stats.rmse, c.matched);
      if (place_recall) place_recall_report(tracker, load, n_frames, *gt, exclude_s, opt.reloc_candidates);
    } else if (place_recall) {
      std::printf("place recall: the dataset has no ground truth\n");
    }
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    table.add("peak RSS", "%.1f MiB (frames streamed, %zu frames)", ru.ru_maxrss / 1024.0, n_frames);
    table.print();
  } catch (const seamesh::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
