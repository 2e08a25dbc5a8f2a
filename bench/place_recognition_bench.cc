// place_recognition_bench: the bag-of-words index at scale. Fills a
// KeyFrameDatabase with --keyframes BoW vectors of real ORB descriptors and
// times KeyFrameDatabase::query (median, p95) and Vocabulary::transform of a
// frame of ~--features features.
// The keyframes are augmented views of the real underwater images in
// ../shared/data/underwater (uieb90, u45, euvp23: 256x256 each): every
// keyframe is one image under its own random similarity (scale 2-3.2, so the
// 640x480 crop holds ~1000 features, rotation +-20 degrees, shift), gain,
// offset, blur and noise. Queries are other augmentations of the same images,
// so they share words with many keyframes, as a revisit does.
// --recall DIR: retrieval on held-out images (e.g. underwater/u45, which the
// shipped vocabulary was not trained on): a database of one augmented view
// per image, queried with another view of each; prints recall@1.
// --revisit DATASET (TUM layout with groundtruth.txt): place recognition
// alone on a real sequence. Every frame is in the database; each frame's top
// candidate stamped more than --window-s away is a true revisit when its
// ground-truth pose is within 0.3 m and 20 degrees of the frame's. For each
// score threshold: precision (true among the tops kept) and recall (true tops
// kept among the frames that have a true revisit outside the window).
// `--help` lists the options.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "seamesh/core/error.h"
#include "seamesh/core/stats.h"
#include "seamesh/core/timer.h"
#include "seamesh/io/trajectory_io.h"
#include "seamesh/tracking/keyframe_database.h"
#include "seamesh/tracking/orb_extractor.h"
#include "seamesh/tracking/tracker.h"
#include "seamesh/tracking/vocabulary.h"

namespace {

namespace fs = std::filesystem;
using namespace seamesh;
using namespace seamesh::tracking;

std::vector<cv::Mat> load_images(const std::vector<std::string>& dirs) {
  std::vector<std::string> files;
  for (const std::string& d : dirs) {
    if (!fs::is_directory(d)) continue;
    for (const auto& e : fs::directory_iterator(d))
      if (e.path().extension() == ".png" || e.path().extension() == ".jpg") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  std::vector<cv::Mat> out;
  for (const auto& f : files) {
    cv::Mat g = cv::imread(f, cv::IMREAD_GRAYSCALE);
    if (g.empty()) throw IoError("cannot read image '" + f + "'");
    out.push_back(g);
  }
  if (out.empty()) throw IoError("no images in '" + dirs.front() + "' and the folders beside it");
  return out;
}

// One 640x480 augmented view of an image, the same for the same seed.
cv::Mat augment(const cv::Mat& g, uint64_t seed) {
  cv::RNG rng(seed);
  const double scale = rng.uniform(2.0, 3.2), angle = rng.uniform(-20.0, 20.0);
  const cv::Point2f c(g.cols * 0.5f, g.rows * 0.5f);
  cv::Mat M = cv::getRotationMatrix2D(c, angle, scale);
  M.at<double>(0, 2) += 320 - c.x + rng.uniform(-40.0, 40.0);
  M.at<double>(1, 2) += 240 - c.y + rng.uniform(-40.0, 40.0);
  cv::Mat out;
  cv::warpAffine(g, out, M, cv::Size(640, 480), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  out.convertTo(out, CV_32F, rng.uniform(0.8, 1.2), rng.uniform(-15.0, 15.0));
  const double blur = rng.uniform(0.0, 1.2);
  if (blur > 0.3) cv::GaussianBlur(out, out, cv::Size(0, 0), blur);
  cv::Mat noise(out.size(), CV_32F);
  rng.fill(noise, cv::RNG::NORMAL, 0, 3);
  out += noise;
  out.convertTo(out, CV_8U);
  return out;
}

// Frame files and stamps of a TUM-layout sequence (rgb.txt).
std::vector<std::pair<double, std::string>> tum_frames(const std::string& dir) {
  std::ifstream in(dir + "/rgb.txt");
  if (!in) throw IoError("cannot read '" + dir + "/rgb.txt'");
  std::vector<std::pair<double, std::string>> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    double t;
    std::string f;
    if (ss >> t >> f) out.emplace_back(t, dir + "/" + f);
  }
  return out;
}

const Pose* pose_at(const Trajectory& gt, double t) {
  const Pose* best = nullptr;
  double best_dt = 0.02;
  for (const auto& p : gt)
    if (std::abs(p.stamp_s - t) < best_dt) best_dt = std::abs(p.stamp_s - t), best = &p.T_world_cam;
  return best;
}

bool same_view(const Pose* a, const Pose* b) {
  if (!a || !b) return false;
  const double angle_deg = Eigen::AngleAxisd(a->linear().transpose() * b->linear()).angle() * 180.0 / M_PI;
  return (a->translation() - b->translation()).norm() < 0.3 && angle_deg < 20.0;
}

void revisit(const std::string& dir, double window_s, const Vocabulary& voc, const OrbExtractor& extractor) {
  const auto frames = tum_frames(dir);
  const Trajectory gt = read_tum(dir + "/groundtruth.txt");
  std::vector<BowVector> bows(frames.size());
  std::vector<const Pose*> pose(frames.size());
  KeyFrameDatabase db;
  for (size_t i = 0; i < frames.size(); ++i) {
    const cv::Mat g = cv::imread(frames[i].second, cv::IMREAD_GRAYSCALE);
    if (g.empty()) throw IoError("cannot read image '" + frames[i].second + "'");
    std::vector<cv::KeyPoint> kps;
    cv::Mat d;
    extractor.extract(g, kps, d);
    voc.transform(d, bows[i]);
    pose[i] = pose_at(gt, frames[i].first);
    db.add(static_cast<int>(i), bows[i]);
  }
  // Per frame: its top candidate outside the window, whether it is right,
  // and whether any frame outside the window is a true revisit.
  std::vector<std::pair<double, bool>> tops;
  int with_revisit = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (!pose[i]) continue;
    bool any = false;
    for (size_t j = 0; j < frames.size() && !any; ++j)
      any = std::abs(frames[j].first - frames[i].first) > window_s && same_view(pose[i], pose[j]);
    with_revisit += any ? 1 : 0;
    const auto c = db.query(
        bows[i], [&](int id) { return std::abs(frames[id].first - frames[i].first) > window_s; }, 0.0, 0.0, 1);
    if (!c.empty()) tops.emplace_back(c[0].score, same_view(pose[i], pose[c[0].keyframe_id]));
  }
  std::printf("revisits on %s (window +-%.1f s): %zu frames, %d with a true revisit outside the window\n", dir.c_str(),
              window_s, frames.size(), with_revisit);
  std::printf("%10s %8s %10s %8s\n", "min score", "kept", "precision", "recall");
  for (double th : {0.0, 0.10, 0.15, 0.20, 0.25, 0.30, 0.35, 0.40}) {
    int kept = 0, right = 0;
    for (const auto& [score, ok] : tops)
      if (score >= th) ++kept, right += ok ? 1 : 0;
    std::printf("%10.2f %8d %10.3f %8.3f\n", th, kept, kept ? double(right) / kept : 0.0,
                with_revisit ? double(right) / with_revisit : 0.0);
  }
}

// Resident set size now (VmRSS), MB.
double rss_mb() {
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") {
      double kb = 0;
      in >> kb;
      return kb / 1024.0;
    }
    std::getline(in, key);
  }
  return 0;
}

void print_row(const char* what, const std::vector<double>& ms) {
  std::printf("%-34s median %8.3f ms   p95 %8.3f ms   (n = %zu)\n", what, median(ms), quantile(ms, 0.95), ms.size());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"place_recognition_bench: KeyFrameDatabase::query and Vocabulary::transform at scale"};
  std::string data = SEAMESH_BENCH_DATA_DIR, vocab_path;
  std::string recall_dir, revisit_dir;
  double window_s = 1.0;
  app.add_option("--revisit", revisit_dir, "Also: precision and recall of revisits on this TUM-layout sequence");
  app.add_option("--window-s", window_s, "--revisit: candidates must be stamped further than this away")
      ->capture_default_str();
  int keyframes = 10000, queries = 300, features = 1000, threads = 2;
  app.add_option("--recall", recall_dir, "Also: recall@1 of augmented views of the images of this folder");
  app.add_option("--data", data, "Shared data folder (holds underwater/)")->capture_default_str();
  app.add_option("--vocab", vocab_path, "Vocabulary file (default: the shipped one)");
  app.add_option("--keyframes", keyframes, "Keyframes in the database")->capture_default_str();
  app.add_option("--queries", queries, "Timed queries")->capture_default_str();
  app.add_option("--features", features, "ORB features per frame")->capture_default_str();
  app.add_option("--threads", threads, "Threads for the (untimed) feature extraction")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    if (vocab_path.empty()) vocab_path = default_vocabulary_path();
    if (vocab_path.empty()) throw Error("no vocabulary found; give --vocab");
    const Vocabulary voc = Vocabulary::load(vocab_path);
    const std::string uw = data + "/underwater/";
    const std::vector<cv::Mat> base = load_images({uw + "uieb90/raw", uw + "u45", uw + "euvp23/raw"});
    OrbOptions orb = TrackingOptions{}.orb;
    orb.n_features = features;
    const OrbExtractor extractor(orb);
    if (!revisit_dir.empty()) revisit(revisit_dir, window_s, voc, extractor);
    if (!recall_dir.empty()) {
      const std::vector<cv::Mat> held = load_images({recall_dir});
      KeyFrameDatabase rdb;
      std::vector<BowVector> q(held.size());
      for (size_t i = 0; i < held.size(); ++i) {
        std::vector<cv::KeyPoint> kps;
        cv::Mat d;
        extractor.extract(augment(held[i], 2 * i + 1), kps, d);
        BowVector b;
        voc.transform(d, b);
        rdb.add(static_cast<int>(i), b);
        extractor.extract(augment(held[i], 2 * i + 2), kps, d);
        voc.transform(d, q[i]);
      }
      int hits = 0;
      std::vector<double> right, best_wrong;
      for (size_t i = 0; i < held.size(); ++i) {
        const auto c = rdb.query(q[i], {}, 0.0, 0.0, 0);
        hits += !c.empty() && c[0].keyframe_id == static_cast<int>(i) ? 1 : 0;
        double r = 0, w = 0;
        for (const auto& x : c) (x.keyframe_id == static_cast<int>(i) ? r : w) = std::max(x.keyframe_id == static_cast<int>(i) ? r : w, x.score);
        right.push_back(r);
        best_wrong.push_back(w);
      }
      std::printf("recall@1 on augmented views of %s: %d of %zu; score of the right image: median %.3f; best "
                  "wrong one: median %.3f\n",
                  recall_dir.c_str(), hits, held.size(), median(right), median(best_wrong));
    }
    if (keyframes <= 0) return 0;
    std::printf("vocabulary %s: %d words (k %d, L %d); %zu base images; %d keyframes of %d features\n",
                vocab_path.c_str(), voc.num_words(), voc.branching(), voc.levels(), base.size(), keyframes, features);

    // Keyframes and queries: BoW vectors of augmented views (untimed setup).
    const int total = keyframes + queries;
    std::vector<BowVector> bows(total);
    std::vector<cv::Mat> query_desc(queries);
    std::vector<int> n_feat(total, 0);
    Stopwatch setup;
    std::vector<std::thread> pool;
    for (int t = 0; t < std::max(1, threads); ++t)
      pool.emplace_back([&, t] {
        for (int i = t; i < total; i += std::max(1, threads)) {
          const cv::Mat view = augment(base[i % base.size()], 1000003ull * i + 17);
          std::vector<cv::KeyPoint> kps;
          cv::Mat d;
          extractor.extract(view, kps, d);
          n_feat[i] = d.rows;
          voc.transform(d, bows[i]);
          if (i >= keyframes) query_desc[i - keyframes] = d;
        }
      });
    for (auto& th : pool) th.join();
    std::vector<double> nf(n_feat.begin(), n_feat.end()), nw;
    for (const auto& b : bows) nw.push_back(static_cast<double>(b.entries.size()));
    std::printf("setup %.1f s; features per frame: median %.0f; words per frame: median %.0f\n",
                setup.elapsed_ms() / 1000.0, median(nf), median(nw));

    KeyFrameDatabase db;
    std::vector<double> add_ms;
    const double rss_before_mb = rss_mb();
    for (int i = 0; i < keyframes; ++i) {
      Stopwatch sw;
      db.add(i, bows[i]);
      add_ms.push_back(sw.elapsed_ms());
    }
    std::printf("database of %d keyframes: resident memory +%.0f MB\n", keyframes, rss_mb() - rss_before_mb);

    // Wall time, and the thread's CPU time (without the waits for a core on a
    // shared machine).
    std::vector<double> query_ms, query_cpu_ms, query_all_ms, transform_ms, results;
    for (int q = 0; q < queries; ++q) {
      const BowVector& b = bows[keyframes + q];
      Stopwatch sw;
      CpuStopwatch cpu;
      const auto c = db.query(b, [](int id) { return id % 10 != 0; }, 0.8, 0.0, 0);
      query_cpu_ms.push_back(cpu.elapsed_ms());
      query_ms.push_back(sw.elapsed_ms());
      results.push_back(static_cast<double>(c.size()));
      sw.reset();
      db.query(b, {}, 0.0, 0.0, 0);
      query_all_ms.push_back(sw.elapsed_ms());
      BowVector tb;
      FeatureVector tf;
      sw.reset();
      voc.transform(query_desc[q], tb, tf, voc.default_direct_levels_up());
      transform_ms.push_back(sw.elapsed_ms());
    }
    std::vector<double> erase_ms;
    for (int i = 0; i < std::min(keyframes, 300); ++i) {
      Stopwatch sw;
      db.erase(i * (keyframes / std::min(keyframes, 300)));
      erase_ms.push_back(sw.elapsed_ms());
    }
    print_row("query (ratio 0.8, accept fn)", query_ms);
    print_row("  the same, thread CPU time", query_cpu_ms);
    print_row("query (ratio 0, all candidates)", query_all_ms);
    print_row("transform + direct index", transform_ms);
    print_row("add", add_ms);
    print_row("erase", erase_ms);
    std::printf("candidates per query (ratio 0.8): median %.0f\n", median(results));
  } catch (const seamesh::Error& e) {
    std::fprintf(stderr, "place_recognition_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
