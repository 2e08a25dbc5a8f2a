#include "seamesh/tracking/vocabulary.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <iostream>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "seamesh/core/error.h"
#include "seamesh/core/testing.h"
#ifdef SEAMESH_HAVE_IO
#include "seamesh/io/trajectory_io.h"
#endif
#include "seamesh/tracking/keyframe_database.h"
#include "seamesh/tracking/orb_extractor.h"
#include "seamesh/tracking/tracker.h"

namespace seamesh::tracking {
namespace {

namespace fs = std::filesystem;

// Images of descriptors drawn around a few random prototypes with a few bits
// flipped: clustered like real ORB descriptors, and cheap to make.
std::vector<cv::Mat> synthetic_images(int n_images, int per_image, int n_prototypes, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<cv::Mat> protos;
  for (int p = 0; p < n_prototypes; ++p) {
    cv::Mat d(1, 32, CV_8U);
    for (int b = 0; b < 32; ++b) d.at<uchar>(0, b) = static_cast<uchar>(rng());
    protos.push_back(d);
  }
  std::vector<cv::Mat> images;
  for (int i = 0; i < n_images; ++i) {
    cv::Mat m(per_image, 32, CV_8U);
    for (int r = 0; r < per_image; ++r) {
      protos[rng() % n_prototypes].copyTo(m.row(r));
      for (int f = 0; f < 12; ++f) {
        const int bit = static_cast<int>(rng() % 256);
        m.at<uchar>(r, bit / 8) ^= static_cast<uchar>(1u << (bit % 8));
      }
    }
    images.push_back(m);
  }
  return images;
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void write_bytes(const std::string& path, const std::string& s) {
  std::ofstream out(path, std::ios::binary);
  out << s;
}

VocabularyTrainOptions small_options(uint64_t seed = 7) {
  VocabularyTrainOptions o;
  o.k = 6;
  o.levels = 3;
  o.seed = seed;
  return o;
}

TEST(Vocabulary, TrainingIsDeterministicForASeed) {
  const auto imgs = synthetic_images(30, 200, 40, 1);
  const std::string dir = testing::make_temp_dir("vocab_det");
  Vocabulary::train(imgs, small_options(7)).save(dir + "/a.vocab");
  Vocabulary::train(imgs, small_options(7)).save(dir + "/b.vocab");
  Vocabulary::train(imgs, small_options(8)).save(dir + "/c.vocab");
  EXPECT_EQ(read_bytes(dir + "/a.vocab"), read_bytes(dir + "/b.vocab"));
  EXPECT_NE(read_bytes(dir + "/a.vocab"), read_bytes(dir + "/c.vocab"));
  const Vocabulary v = Vocabulary::load(dir + "/a.vocab");
  EXPECT_EQ(v.branching(), 6);
  EXPECT_EQ(v.levels(), 3);
  EXPECT_EQ(v.training_images(), 30);
  EXPECT_GT(v.num_words(), 40);
  EXPECT_LE(v.num_words(), 6 * 6 * 6);
}

TEST(Vocabulary, SaveLoadRoundTripIsEqual) {
  const auto imgs = synthetic_images(20, 150, 30, 2);
  const Vocabulary v = Vocabulary::train(imgs, small_options());
  const std::string dir = testing::make_temp_dir("vocab_rt");
  v.save(dir + "/v.vocab");
  const Vocabulary w = Vocabulary::load(dir + "/v.vocab");
  w.save(dir + "/w.vocab");
  EXPECT_EQ(read_bytes(dir + "/v.vocab"), read_bytes(dir + "/w.vocab"));
  ASSERT_EQ(v.num_words(), w.num_words());
  for (int i = 0; i < v.num_words(); ++i) EXPECT_EQ(v.word_weight(i), w.word_weight(i));
  for (const cv::Mat& img : imgs) {
    BowVector a, b;
    FeatureVector fa, fb;
    v.transform(img, a, fa, 1);
    w.transform(img, b, fb, 1);
    EXPECT_EQ(a.entries, b.entries);
    EXPECT_EQ(fa.entries, fb.entries);
  }
}

void expect_load_error(const std::string& path, const std::string& what) {
  try {
    Vocabulary::load(path);
    ADD_FAILURE() << "no error loading " << path;
  } catch (const IoError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

TEST(Vocabulary, LoadErrorsNameTheFile) {
  const std::string dir = testing::make_temp_dir("vocab_err");
  expect_load_error(dir + "/missing.vocab", "does not exist");
  Vocabulary::train(synthetic_images(10, 100, 20, 3), small_options()).save(dir + "/good.vocab");
  const std::string good = read_bytes(dir + "/good.vocab");
  write_bytes(dir + "/short.vocab", good.substr(0, good.size() / 2));
  expect_load_error(dir + "/short.vocab", "truncated");
  write_bytes(dir + "/tiny.vocab", good.substr(0, 10));
  expect_load_error(dir + "/tiny.vocab", "truncated");
  write_bytes(dir + "/garbage.vocab", std::string(5000, 'x'));
  expect_load_error(dir + "/garbage.vocab", "magic");
  std::string version = good;
  version[8] = 9;
  write_bytes(dir + "/version.vocab", version);
  expect_load_error(dir + "/version.vocab", "version");
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x10;
  write_bytes(dir + "/flipped.vocab", flipped);
  expect_load_error(dir + "/flipped.vocab", "checksum");
  write_bytes(dir + "/long.vocab", good + "extra");
  expect_load_error(dir + "/long.vocab", "trailing");
}

TEST(Vocabulary, BadInputThrows) {
  VocabularyTrainOptions o;
  o.k = 1;
  EXPECT_THROW(o.check(), Error);
  EXPECT_THROW(Vocabulary::train({cv::Mat(5, 16, CV_8U, cv::Scalar(0))}, VocabularyTrainOptions{}), Error);
  EXPECT_THROW(Vocabulary::train({cv::Mat()}, VocabularyTrainOptions{}), Error);
  EXPECT_THROW(Vocabulary::train(synthetic_images(1, 50, 10, 4), small_options()), Error);
  const Vocabulary v = Vocabulary::train(synthetic_images(5, 50, 10, 4), small_options());
  BowVector b;
  EXPECT_THROW(v.transform(cv::Mat(3, 32, CV_32F, cv::Scalar(0)), b), Error);
  Vocabulary empty;
  EXPECT_TRUE(empty.empty());
  empty.transform(synthetic_images(1, 10, 3, 5)[0], b);
  EXPECT_TRUE(b.entries.empty());
}

TEST(Vocabulary, TransformGivesNormalisedSortedVectorsAndADirectIndex) {
  const auto imgs = synthetic_images(25, 300, 60, 5);
  const Vocabulary v = Vocabulary::train(imgs, small_options());
  for (const cv::Mat& img : synthetic_images(5, 300, 60, 5)) {
    for (int up : {0, 1, 2, 3, 5}) {
      BowVector bow;
      FeatureVector fv;
      v.transform(img, bow, fv, up);
      ASSERT_FALSE(bow.entries.empty());
      double sum = 0;
      for (size_t i = 0; i < bow.entries.size(); ++i) {
        EXPECT_GT(bow.entries[i].second, 0.f);
        if (i > 0) {
          EXPECT_LT(bow.entries[i - 1].first, bow.entries[i].first);
        }
        sum += bow.entries[i].second;
      }
      EXPECT_NEAR(sum, 1.0, 1e-5);
      // Every feature exactly once, nodes ascending, indices ascending.
      std::vector<int> seen(img.rows, 0);
      for (size_t i = 0; i < fv.entries.size(); ++i) {
        if (i > 0) {
          EXPECT_LT(fv.entries[i - 1].first, fv.entries[i].first);
        }
        EXPECT_TRUE(std::is_sorted(fv.entries[i].second.begin(), fv.entries[i].second.end()));
        for (int r : fv.entries[i].second) ++seen[r];
      }
      for (int s : seen) EXPECT_EQ(s, 1);
      if (up >= v.levels()) {
        ASSERT_EQ(fv.entries.size(), 1u);
        EXPECT_EQ(fv.entries[0].first, 0u);  // the root
      }
      if (up == 0) {
        // Grouped by word: features of one group share their word.
        for (const auto& [node, rows] : fv.entries)
          for (int r : rows) EXPECT_EQ(v.word_of(img.ptr<uchar>(r)), v.word_of(img.ptr<uchar>(rows[0])));
      }
    }
  }
}

TEST(Vocabulary, ScoreIsOneForTheSameVectorAndZeroForDisjoint) {
  BowVector a{{{1, 0.5f}, {4, 0.25f}, {9, 0.25f}}};
  BowVector b{{{2, 0.6f}, {5, 0.4f}}};
  BowVector c{{{1, 0.25f}, {5, 0.25f}, {9, 0.5f}}};
  EXPECT_NEAR(Vocabulary::score(a, a), 1.0, 1e-7);
  EXPECT_NEAR(Vocabulary::score(a, b), 0.0, 1e-7);
  // 1 - 0.5 * (|0.5-0.25| + 0.25 + 0.25 + |0.25-0.5|) = 0.5
  EXPECT_NEAR(Vocabulary::score(a, c), 0.5, 1e-7);
  EXPECT_NEAR(Vocabulary::score(c, a), Vocabulary::score(a, c), 1e-12);
  const Vocabulary v = Vocabulary::train(synthetic_images(20, 200, 30, 6), small_options());
  const auto imgs = synthetic_images(2, 200, 30, 6);
  BowVector x, y;
  v.transform(imgs[0], x);
  v.transform(imgs[1], y);
  EXPECT_NEAR(Vocabulary::score(x, x), 1.0, 1e-5);
  const double s = Vocabulary::score(x, y);
  EXPECT_GT(s, 0.0);
  EXPECT_LT(s, 1.0);
}

// ---------------------------------------------------------------- real images
cv::Mat gray(const std::string& path) {
  cv::Mat g = cv::imread(path, cv::IMREAD_GRAYSCALE);
  EXPECT_FALSE(g.empty()) << path;
  return g;
}

cv::Mat orb(const OrbExtractor& x, const cv::Mat& g) {
  std::vector<cv::KeyPoint> kps;
  cv::Mat d;
  x.extract(g, kps, d);
  return d;
}

std::vector<std::string> files_in(const std::string& dir, const std::string& ext) {
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ext) v.push_back(e.path().string());
  std::sort(v.begin(), v.end());
  return v;
}

Vocabulary shipped() {
  const std::string path = default_vocabulary_path();
  if (path.empty()) return Vocabulary();
  return Vocabulary::load(path);
}

TEST(ShippedVocabulary, IsFoundAndLoads) {
  const std::string path = default_vocabulary_path();
  ASSERT_FALSE(path.empty()) << "data/vocabulary/seamesh_orb.vocab not found";
  const Vocabulary v = Vocabulary::load(path);
  EXPECT_GE(v.num_words(), 1000);
  EXPECT_GE(v.training_images(), 100);
}

#ifdef SEAMESH_HAVE_IO
const Pose* pose_at(const Trajectory& gt, double t) {
  const Pose* best = nullptr;
  double best_dt = 0.02;
  for (const auto& p : gt)
    if (std::abs(p.stamp_s - t) < best_dt) best_dt = std::abs(p.stamp_s - t), best = &p.T_world_cam;
  return best;
}

TEST(ShippedVocabulary, EnvironmentOverridesTheSearch) {
  const std::string dir = testing::make_temp_dir("vocab_env");
  setenv("SEAMESH_VOCABULARY", (dir + "/mine.vocab").c_str(), 1);
  const std::string found = default_vocabulary_path();
  unsetenv("SEAMESH_VOCABULARY");
  EXPECT_EQ(found, dir + "/mine.vocab");  // as given, even though missing: load() names it
  EXPECT_NE(default_vocabulary_path(), dir + "/mine.vocab");
}

// TUM fr1/rpy (an evaluation sequence, never used in training): keyframes
// every 10th frame; each other frame is a query. The camera turns about a
// nearly fixed point, so a frame may truly see what a keyframe seen long
// before saw: the top candidate counts as close when it is within 10 frames
// (one of the two nearest keyframes), and as right when it is close or its
// ground-truth pose is within 0.3 m and 20 degrees of the query's.
TEST(ShippedVocabulary, RanksATemporallyCloseKeyframeFirstOnRealFrames) {
  const std::string seq = testing::shared_data_dir() + "/tum_fr1_rpy_150";
  SEAMESH_REQUIRE_DATA(seq + "/rgb");
  const Vocabulary v = shipped();
  ASSERT_FALSE(v.empty());
  const Trajectory gt = read_tum(seq + "/groundtruth.txt");
  const OrbExtractor x(TrackingOptions{}.orb);
  const auto files = files_in(seq + "/rgb", ".png");
  ASSERT_GE(files.size(), 100u);
  KeyFrameDatabase db;
  std::vector<BowVector> bows(files.size());
  for (size_t i = 0; i < files.size(); ++i) {
    v.transform(orb(x, gray(files[i])), bows[i]);
    if (i % 10 == 0) db.add(static_cast<int>(i), bows[i]);
  }
  auto stamp = [&](size_t i) { return std::stod(fs::path(files[i]).stem().string()); };
  int queries = 0, close = 0, right = 0;
  for (size_t i = 0; i < files.size(); ++i) {
    if (i % 10 == 0) continue;
    const auto c = db.query(bows[i], {}, 0.0, 0.0, 1);
    ++queries;
    if (c.empty()) continue;
    const int kf = c[0].keyframe_id;
    const bool is_close = std::abs(kf - static_cast<int>(i)) <= 10;
    close += is_close ? 1 : 0;
    const Pose* a = pose_at(gt, stamp(i));
    const Pose* b = pose_at(gt, stamp(kf));
    bool same_view = false;
    if (a && b) {
      const double angle_deg = Eigen::AngleAxisd(a->linear().transpose() * b->linear()).angle() * 180.0 / M_PI;
      same_view = (a->translation() - b->translation()).norm() < 0.3 && angle_deg < 20.0;
    }
    right += is_close || same_view ? 1 : 0;
  }
  RecordProperty("close_first", close);
  RecordProperty("right_first", right);
  RecordProperty("queries", queries);
  std::cout << "top candidate within 10 frames: " << close << " of " << queries << "; close or the same view: " << right
            << "\n";
  EXPECT_GE(close, 0.7 * queries) << close << " of " << queries;
  EXPECT_GE(right, 0.9 * queries) << right << " of " << queries;
}
#endif  // SEAMESH_HAVE_IO

// Held-out real underwater images (u45 is not in the training set): an image
// scores higher against a slightly blurred and shifted copy of itself than
// against any other image of the set.
TEST(ShippedVocabulary, NearDuplicatesOutscoreDistinctUnderwaterImages) {
  const std::string dir = testing::shared_data_dir() + "/underwater/u45";
  SEAMESH_REQUIRE_DATA(dir);
  const Vocabulary v = shipped();
  ASSERT_FALSE(v.empty());
  const OrbExtractor x(TrackingOptions{}.orb);
  const auto files = files_in(dir, ".png");
  ASSERT_GE(files.size(), 20u);
  std::vector<BowVector> orig(files.size()), dup(files.size());
  for (size_t i = 0; i < files.size(); ++i) {
    const cv::Mat g = gray(files[i]);
    v.transform(orb(x, g), orig[i]);
    cv::Mat blurred, shifted;
    cv::GaussianBlur(g, blurred, cv::Size(5, 5), 1.0);
    const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, 5, 0, 1, 3);
    cv::warpAffine(blurred, shifted, M, g.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
    v.transform(orb(x, shifted), dup[i]);
  }
  int wins = 0;
  for (size_t i = 0; i < files.size(); ++i) {
    const double s_dup = Vocabulary::score(orig[i], dup[i]);
    double s_other = 0;
    for (size_t j = 0; j < files.size(); ++j)
      if (j != i) s_other = std::max(s_other, Vocabulary::score(orig[i], orig[j]));
    wins += s_dup > s_other ? 1 : 0;
  }
  EXPECT_GE(wins, 0.95 * files.size()) << wins << " of " << files.size();
}

}  // namespace
}  // namespace seamesh::tracking
