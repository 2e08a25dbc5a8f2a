// `seamesh vocab train` and `seamesh vocab info`: the bag-of-words vocabulary
// of place recognition (tracking/vocabulary.h).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "command.h"
#include "seamesh/core/error.h"
#include "seamesh/core/timer.h"
#include "seamesh/tracking/orb_extractor.h"
#include "seamesh/tracking/tracker.h"
#include "seamesh/tracking/vocabulary.h"

namespace seamesh::cli {
namespace {

namespace fs = std::filesystem;

bool is_training_image(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), ::tolower);
  return e == ".png" || e == ".jpg" || e == ".jpeg";
}

// The images named: a file as it is, a folder's jpg/png files recursively,
// each folder's list sorted; in the order the arguments give.
std::vector<fs::path> training_images(const std::vector<std::string>& args) {
  std::vector<fs::path> out;
  for (const std::string& a : args) {
    if (fs::is_regular_file(a)) {
      if (!is_training_image(a)) throw IoError(fmt::format("vocab train: '{}' is not a jpg or png image", a));
      out.emplace_back(a);
    } else if (fs::is_directory(a)) {
      std::vector<fs::path> v;
      for (const auto& e : fs::recursive_directory_iterator(a, fs::directory_options::follow_directory_symlink))
        if (e.is_regular_file() && is_training_image(e.path())) v.push_back(e.path());
      if (v.empty()) throw IoError(fmt::format("vocab train: folder '{}' holds no jpg or png image", a));
      std::sort(v.begin(), v.end());
      out.insert(out.end(), v.begin(), v.end());
    } else {
      throw IoError(fmt::format("vocab train: '{}' does not exist", a));
    }
  }
  return out;
}

struct TrainArgs {
  std::vector<std::string> images;
  std::string out;
  int k = 10, levels = 4, features = -1, iterations = 10;
  uint64_t seed = 1;
};

void run_train(const TrainArgs& a) {
  tracking::VocabularyTrainOptions o;
  o.k = a.k;
  o.levels = a.levels;
  o.seed = a.seed;
  o.max_iterations = a.iterations;
  o.check();
  tracking::OrbOptions orb = TrackingOptions{}.orb;
  if (a.features > 0) orb.n_features = a.features;
  orb.check();
  const auto files = training_images(a.images);
  const tracking::OrbExtractor extractor(orb);
  std::vector<cv::Mat> descs;
  descs.reserve(files.size());
  size_t n_desc = 0;
  Stopwatch sw;
  for (const auto& f : files) {
    const cv::Mat img = cv::imread(f.string(), cv::IMREAD_GRAYSCALE);
    if (img.empty()) throw IoError(fmt::format("vocab train: cannot read image '{}'", f.string()));
    std::vector<cv::KeyPoint> kps;
    cv::Mat d;
    extractor.extract(img, kps, d);
    if (d.rows == 0) spdlog::warn("vocab train: no ORB features in '{}'", f.string());
    n_desc += d.rows;
    descs.push_back(d);
  }
  spdlog::info("vocab train: {} descriptors from {} images ({} features each at most) in {:.1f} s", n_desc,
               files.size(), orb.n_features, sw.elapsed_ms() / 1000.0);
  sw.reset();
  const tracking::Vocabulary v = tracking::Vocabulary::train(descs, o);
  spdlog::info("vocab train: k {}, {} levels, seed {}: {} words ({} nodes) in {:.1f} s", o.k, o.levels, o.seed,
               v.num_words(), v.num_nodes(), sw.elapsed_ms() / 1000.0);
  v.save(a.out);
  spdlog::info("vocab train: wrote '{}' ({} bytes)", a.out, fs::file_size(a.out));
}

void run_info(std::string path) {
  if (path.empty()) {
    path = tracking::default_vocabulary_path();
    if (path.empty())
      throw IoError("vocab info: no vocabulary given and the shipped one (seamesh_orb.vocab) was not found "
                    "(looked in $SEAMESH_VOCABULARY, ../share/seamesh beside the binary, the install prefix and "
                    "the source tree)");
  }
  const tracking::Vocabulary v = tracking::Vocabulary::load(path);
  int zero = 0;
  double max_w = 0;
  for (int w = 0; w < v.num_words(); ++w) {
    zero += v.word_weight(w) <= 0 ? 1 : 0;
    max_w = std::max<double>(max_w, v.word_weight(w));
  }
  std::cout << fmt::format(
      "file: {}\nbytes: {}\nwords: {}\nnodes: {}\nbranching (k): {}\nlevels (L): {}\ntraining images: {}\n"
      "words of weight 0 (in every training image): {}\nlargest IDF weight: {:.3f}\n",
      path, fs::file_size(path), v.num_words(), v.num_nodes(), v.branching(), v.levels(), v.training_images(), zero,
      max_w);
}

const Registrar kRegistrar(47, [](CLI::App& app) {
  CLI::App* vocab = app.add_subcommand("vocab", "Bag-of-words vocabulary for place recognition: train, info");
  vocab->require_subcommand(1);
  {
    auto a = std::make_shared<TrainArgs>();
    CLI::App* c = vocab->add_subcommand(
        "train", "Train a vocabulary tree on the ORB features of images (the tracker's extractor and settings)");
    c->add_option("IMAGES", a->images, "Image files or folders (searched recursively for jpg/png, sorted)")
        ->required();
    c->add_option("--out", a->out, "Vocabulary file to write")->required();
    c->add_option("--k", a->k, "Branching factor, 2-64")->capture_default_str();
    c->add_option("--levels", a->levels, "Depth of the tree, 1-8 (words: up to k^levels)")->capture_default_str();
    c->add_option("--features", a->features, "ORB features per image (default: ORBextractor.nFeatures' default)");
    c->add_option("--iterations", a->iterations, "k-majority iterations per node, 1-100")->capture_default_str();
    c->add_option("--seed", a->seed, "Seed of the k-means++ seeding")->capture_default_str();
    c->callback([a] { run_train(*a); });
  }
  {
    auto path = std::make_shared<std::string>();
    CLI::App* c = vocab->add_subcommand("info", "Print a vocabulary's size and shape");
    c->add_option("FILE", *path, "Vocabulary file (default: the shipped one)");
    c->callback([path] { run_info(*path); });
  }
});

}  // namespace
}  // namespace seamesh::cli
