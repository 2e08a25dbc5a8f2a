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
// per image, queried with another view of each; prints recall@1. `--help`
// lists the options.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "seamesh/core/error.h"
#include "seamesh/core/stats.h"
#include "seamesh/core/timer.h"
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

void print_row(const char* what, const std::vector<double>& ms) {
  std::printf("%-34s median %8.3f ms   p95 %8.3f ms   (n = %zu)\n", what, median(ms), quantile(ms, 0.95), ms.size());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"place_recognition_bench: KeyFrameDatabase::query and Vocabulary::transform at scale"};
  std::string data = SEAMESH_BENCH_DATA_DIR, vocab_path;
  std::string recall_dir;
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
      if (keyframes <= 0) return 0;
    }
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
    for (int i = 0; i < keyframes; ++i) {
      Stopwatch sw;
      db.add(i, bows[i]);
      add_ms.push_back(sw.elapsed_ms());
    }

    std::vector<double> query_ms, query_all_ms, transform_ms, results;
    for (int q = 0; q < queries; ++q) {
      const BowVector& b = bows[keyframes + q];
      Stopwatch sw;
      const auto c = db.query(b, [](int id) { return id % 10 != 0; }, 0.8, 0.0, 0);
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
