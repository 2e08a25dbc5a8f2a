#include "seamesh/tracking/keyframe_database.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <thread>

namespace seamesh::tracking {
namespace {

// A random L1-normalised vector of n distinct words below vocab.
BowVector random_bow(std::mt19937_64& rng, int n, int vocab) {
  std::map<WordId, float> m;
  while (static_cast<int>(m.size()) < n) m[static_cast<WordId>(rng() % vocab)] = 0.1f + (rng() % 1000) / 1000.f;
  double sum = 0;
  for (auto& [w, x] : m) sum += x;
  BowVector b;
  for (auto& [w, x] : m) b.entries.emplace_back(w, static_cast<float>(x / sum));
  return b;
}

int common_words(const BowVector& a, const BowVector& b) {
  int n = 0;
  for (const auto& e : a.entries)
    for (const auto& f : b.entries) n += e.first == f.first ? 1 : 0;
  return n;
}

TEST(KeyFrameDatabase, QueryMatchesABruteForceScan) {
  std::mt19937_64 rng(3);
  KeyFrameDatabase db;
  std::map<int, BowVector> kfs;
  for (int id = 0; id < 300; ++id) {
    kfs[id * 3] = random_bow(rng, 40, 500);
    db.add(id * 3, kfs[id * 3]);
  }
  EXPECT_EQ(db.size(), 300u);
  // Some erased, some replaced.
  for (int id = 0; id < 300; id += 7) {
    db.erase(id * 3);
    kfs.erase(id * 3);
  }
  for (int id = 1; id < 300; id += 11) {
    if (!kfs.count(id * 3)) continue;
    kfs[id * 3] = random_bow(rng, 30, 500);
    db.add(id * 3, kfs[id * 3]);
  }
  db.erase(100000);  // absent: no-op
  EXPECT_EQ(db.size(), kfs.size());
  auto accept = [](int id) { return id % 2 == 0; };
  for (int t = 0; t < 20; ++t) {
    const BowVector q = random_bow(rng, 50, 500);
    for (double ratio : {0.0, 0.8}) {
      const auto got = db.query(q, accept, ratio, 0.05);
      std::vector<PlaceCandidate> want;
      int max_common = 0;
      for (const auto& [id, b] : kfs) {
        const int c = common_words(q, b);
        if (c > 0 && accept(id)) max_common = std::max(max_common, c);
      }
      for (const auto& [id, b] : kfs) {
        const int c = common_words(q, b);
        const double s = Vocabulary::score(q, b);
        if (c > 0 && accept(id) && c >= ratio * max_common && s >= 0.05) want.push_back({id, c, s});
      }
      ASSERT_EQ(got.size(), want.size());
      for (size_t i = 0; i + 1 < got.size(); ++i) EXPECT_GE(got[i].score, got[i + 1].score);
      std::map<int, PlaceCandidate> by_id;
      for (const auto& w : want) by_id.emplace(w.keyframe_id, w);
      for (const auto& g : got) {
        ASSERT_TRUE(by_id.count(g.keyframe_id)) << g.keyframe_id;
        EXPECT_EQ(g.common_words, by_id.at(g.keyframe_id).common_words);
        EXPECT_NEAR(g.score, by_id.at(g.keyframe_id).score, 1e-5);
      }
      const auto top = db.query(q, accept, ratio, 0.05, 3);
      ASSERT_EQ(top.size(), std::min<size_t>(3, got.size()));
      for (size_t i = 0; i < top.size(); ++i) EXPECT_EQ(top[i].keyframe_id, got[i].keyframe_id);
    }
  }
}

TEST(KeyFrameDatabase, FindsTheSameVectorFirstAndKeepsStoredVectors) {
  std::mt19937_64 rng(4);
  KeyFrameDatabase db;
  std::vector<BowVector> v;
  for (int id = 0; id < 50; ++id) {
    v.push_back(random_bow(rng, 60, 2000));
    db.add(id, v.back());
  }
  for (int id = 0; id < 50; ++id) {
    const auto c = db.query(v[id], {}, 0.0, 0.0, 1);
    ASSERT_EQ(c.size(), 1u);
    EXPECT_EQ(c[0].keyframe_id, id);
    EXPECT_NEAR(c[0].score, 1.0, 1e-5);
    EXPECT_EQ(c[0].common_words, 60);
    ASSERT_NE(db.bow(id), nullptr);
    EXPECT_EQ(db.bow(id)->entries, v[id].entries);
  }
  EXPECT_EQ(db.bow(77), nullptr);
  EXPECT_FALSE(db.bow_copy(77).has_value());
  db.erase(5);
  EXPECT_EQ(db.bow(5), nullptr);
  for (const auto& c : db.query(v[5], {}, 0.0)) EXPECT_NE(c.keyframe_id, 5);
  // A query sharing no word finds nothing.
  EXPECT_TRUE(db.query(BowVector{{{5000, 1.f}}}, {}).empty());
  db.clear();
  EXPECT_EQ(db.size(), 0u);
  EXPECT_TRUE(db.query(v[0], {}).empty());
}

// Adds, erases and queries from several threads (the tracker and the loop
// closer); run under the tsan build this checks the locking.
TEST(KeyFrameDatabase, ConcurrentUseIsConsistent) {
  KeyFrameDatabase db;
  std::vector<std::thread> threads;
  for (int t = 0; t < 3; ++t)
    threads.emplace_back([&db, t] {
      std::mt19937_64 rng(10 + t);
      for (int i = 0; i < 200; ++i) {
        const int id = t * 1000 + i;
        const BowVector b = random_bow(rng, 30, 300);
        db.add(id, b);
        const auto c = db.query(b, [t](int k) { return k / 1000 == t; }, 0.0, 0.0, 1);
        ASSERT_FALSE(c.empty());
        EXPECT_EQ(c[0].keyframe_id, id);
        if (i % 3 == 0) db.erase(id);
      }
    });
  for (auto& th : threads) th.join();
  EXPECT_EQ(db.size(), 3u * (200 - 67));
}

}  // namespace
}  // namespace seamesh::tracking
