#include "seamesh/tracking/vocabulary.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <sstream>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/error.h"
#include "seamesh/tracking/map.h"

namespace seamesh::tracking {
namespace {

constexpr int kDescBytes = 32;
constexpr char kMagic[8] = {'S', 'M', 'V', 'O', 'C', 'A', 'B', '\n'};
constexpr uint32_t kFormatVersion = 1;
constexpr size_t kHeaderBytes = 8 + 6 * 4;

void check_descriptors(const cv::Mat& d, const std::string& what) {
  if (d.empty()) return;
  if (d.type() != CV_8U || d.cols != kDescBytes)
    throw Error(fmt::format("{}: descriptors must be CV_8U with {} columns (ORB), got type {} with {} columns", what,
                            kDescBytes, d.type(), d.cols));
}

// A uniform double in [0, 1) from the generator's raw output, the same on
// every standard library (std::uniform_real_distribution is not).
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

uint64_t fnv1a(const char* p, size_t n) {
  uint64_t h = 1469598103934665603ull;
  for (size_t i = 0; i < n; ++i) {
    h ^= static_cast<uint8_t>(p[i]);
    h *= 1099511628211ull;
  }
  return h;
}

void put_u32(std::string& s, uint32_t v) {
  for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void put_u64(std::string& s, uint64_t v) {
  for (int i = 0; i < 8; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
uint32_t get_u32(const char* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(static_cast<uint8_t>(p[i])) << (8 * i);
  return v;
}
uint64_t get_u64(const char* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(static_cast<uint8_t>(p[i])) << (8 * i);
  return v;
}

}  // namespace

void VocabularyTrainOptions::check() const {
  if (k < 2 || k > 64) throw Error(fmt::format("vocabulary training: k = {} is outside [2, 64]", k));
  if (levels < 1 || levels > 8) throw Error(fmt::format("vocabulary training: levels = {} is outside [1, 8]", levels));
  if (std::pow(static_cast<double>(k), levels) > 1e8)
    throw Error(fmt::format("vocabulary training: k^levels = {}^{} exceeds 1e8 words", k, levels));
  if (max_iterations < 1 || max_iterations > 100)
    throw Error(fmt::format("vocabulary training: max_iterations = {} is outside [1, 100]", max_iterations));
}

// Hierarchical k-majority clustering into a pointer-free temporary tree, then
// flattened breadth first into a Vocabulary.
class VocabularyBuilder {
 public:
  VocabularyBuilder(const std::vector<const uchar*>& descs, const VocabularyTrainOptions& o)
      : descs_(descs), o_(o), rng_(o.seed) {}

  Vocabulary build() {
    nodes_.push_back(TNode{});
    std::vector<uint32_t> all(descs_.size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<uint32_t>(i);
    split(0, all);
    return flatten();
  }

 private:
  struct TNode {
    std::array<uchar, kDescBytes> desc{};
    std::vector<int> children;
    int depth = 0;
  };
  const std::vector<const uchar*>& descs_;
  VocabularyTrainOptions o_;
  std::mt19937_64 rng_;
  std::vector<TNode> nodes_;

  int add_child(int parent, const uchar* desc) {
    TNode n;
    std::memcpy(n.desc.data(), desc, kDescBytes);
    n.depth = nodes_[parent].depth + 1;
    nodes_.push_back(n);
    nodes_[parent].children.push_back(static_cast<int>(nodes_.size()) - 1);
    return static_cast<int>(nodes_.size()) - 1;
  }

  // k-means++ seeds: the first uniformly, each next with probability
  // proportional to its squared distance to the nearest seed so far. Fewer
  // than k when the members hold fewer distinct descriptors.
  std::vector<std::array<uchar, kDescBytes>> seed_centres(const std::vector<uint32_t>& members) {
    std::vector<std::array<uchar, kDescBytes>> c;
    auto push = [&](uint32_t m) {
      c.emplace_back();
      std::memcpy(c.back().data(), descs_[m], kDescBytes);
    };
    push(members[static_cast<size_t>(uniform01(rng_) * members.size())]);
    std::vector<double> d2(members.size());
    for (size_t i = 0; i < members.size(); ++i) {
      const double d = hamming(descs_[members[i]], c[0].data());
      d2[i] = d * d;
    }
    while (static_cast<int>(c.size()) < o_.k) {
      double total = 0;
      for (double v : d2) total += v;
      if (total <= 0) break;
      const double r = uniform01(rng_) * total;
      double acc = 0;
      size_t pick = members.size() - 1;
      for (size_t i = 0; i < members.size(); ++i) {
        acc += d2[i];
        if (acc > r && d2[i] > 0) {
          pick = i;
          break;
        }
      }
      if (d2[pick] <= 0) break;
      push(members[pick]);
      for (size_t i = 0; i < members.size(); ++i) {
        const double d = hamming(descs_[members[i]], c.back().data());
        d2[i] = std::min(d2[i], d * d);
      }
    }
    return c;
  }

  // Nearest centre of each member (ties: the lower index). True when any changed.
  bool assign(const std::vector<uint32_t>& members, const std::vector<std::array<uchar, kDescBytes>>& c,
              std::vector<int>& label) {
    bool changed = false;
    for (size_t i = 0; i < members.size(); ++i) {
      int best = 0, best_d = std::numeric_limits<int>::max();
      for (size_t j = 0; j < c.size(); ++j) {
        const int d = hamming(descs_[members[i]], c[j].data());
        if (d < best_d) best_d = d, best = static_cast<int>(j);
      }
      if (label[i] != best) label[i] = best, changed = true;
    }
    return changed;
  }

  // Each centre becomes the bitwise majority of its members (a bit is set
  // when more than half of them have it); a centre without members stays.
  void majority(const std::vector<uint32_t>& members, const std::vector<int>& label,
                std::vector<std::array<uchar, kDescBytes>>& c) {
    std::vector<std::array<int, 8 * kDescBytes>> count(c.size());
    std::vector<int> n(c.size(), 0);
    for (auto& a : count) a.fill(0);
    for (size_t i = 0; i < members.size(); ++i) {
      const uchar* d = descs_[members[i]];
      auto& cnt = count[label[i]];
      ++n[label[i]];
      for (int b = 0; b < kDescBytes; ++b)
        for (int j = 0; j < 8; ++j) cnt[8 * b + j] += (d[b] >> j) & 1;
    }
    for (size_t k = 0; k < c.size(); ++k) {
      if (n[k] == 0) continue;
      for (int b = 0; b < kDescBytes; ++b) {
        uchar v = 0;
        for (int j = 0; j < 8; ++j)
          if (2 * count[k][8 * b + j] > n[k]) v |= static_cast<uchar>(1u << j);
        c[k][b] = v;
      }
    }
  }

  void split(int node, const std::vector<uint32_t>& members) {
    if (nodes_[node].depth >= o_.levels || members.size() <= 1) return;
    if (static_cast<int>(members.size()) <= o_.k) {
      // Few members: each distinct descriptor is a child (a leaf).
      std::vector<uint32_t> distinct;
      for (uint32_t m : members) {
        bool seen = false;
        for (uint32_t d : distinct) seen = seen || std::memcmp(descs_[d], descs_[m], kDescBytes) == 0;
        if (!seen) distinct.push_back(m);
      }
      if (distinct.size() > 1)
        for (uint32_t d : distinct) add_child(node, descs_[d]);
      return;
    }
    auto centres = seed_centres(members);
    if (centres.size() < 2) return;  // all members equal
    std::vector<int> label(members.size(), -1);
    assign(members, centres, label);
    for (int it = 1; it < o_.max_iterations; ++it) {
      majority(members, label, centres);
      if (!assign(members, centres, label)) break;
    }
    std::vector<std::vector<uint32_t>> groups(centres.size());
    for (size_t i = 0; i < members.size(); ++i) groups[label[i]].push_back(members[i]);
    int non_empty = 0;
    for (const auto& g : groups) non_empty += g.empty() ? 0 : 1;
    if (non_empty < 2) return;
    std::vector<std::pair<int, size_t>> children;  // (node, group)
    for (size_t j = 0; j < groups.size(); ++j)
      if (!groups[j].empty()) children.emplace_back(add_child(node, centres[j].data()), j);
    for (auto& [child, j] : children) {
      std::vector<uint32_t> g;
      g.swap(groups[j]);
      split(child, g);
    }
  }

  Vocabulary flatten() {
    Vocabulary v;
    v.k_ = o_.k;
    v.levels_ = o_.levels;
    std::vector<int> order{0};  // breadth-first order of the temporary nodes
    for (size_t i = 0; i < order.size(); ++i)
      for (int c : nodes_[order[i]].children) order.push_back(c);
    const size_t n = order.size();
    v.desc_.resize(n * kDescBytes);
    v.parent_.assign(n, 0);
    v.first_child_.assign(n, 0);
    v.n_children_.assign(n, 0);
    uint32_t next = 1;
    for (size_t i = 0; i < n; ++i) {
      const TNode& t = nodes_[order[i]];
      std::memcpy(&v.desc_[i * kDescBytes], t.desc.data(), kDescBytes);
      v.n_children_[i] = static_cast<uint8_t>(t.children.size());
      if (!t.children.empty()) v.first_child_[i] = next;
      for (size_t c = 0; c < t.children.size(); ++c) v.parent_[next + c] = static_cast<uint32_t>(i);
      next += static_cast<uint32_t>(t.children.size());
    }
    v.index_words();
    return v;
  }
};

Vocabulary::Vocabulary() = default;

void Vocabulary::index_words() {
  const size_t n = parent_.size();
  depth_.assign(n, 0);
  node_word_.assign(n, kNoWord);
  word_node_.clear();
  for (size_t i = 0; i < n; ++i) {
    for (uint32_t c = first_child_[i]; c < first_child_[i] + n_children_[i]; ++c)
      depth_[c] = static_cast<uint8_t>(depth_[i] + 1);
    if (n_children_[i] == 0) {
      node_word_[i] = static_cast<WordId>(word_node_.size());
      word_node_.push_back(static_cast<NodeId>(i));
    }
  }
}

Vocabulary Vocabulary::train(const std::vector<cv::Mat>& descriptors_per_image, const VocabularyTrainOptions& o) {
  o.check();
  std::vector<const uchar*> rows;
  for (size_t i = 0; i < descriptors_per_image.size(); ++i) {
    const cv::Mat& d = descriptors_per_image[i];
    check_descriptors(d, fmt::format("vocabulary training image {}", i));
    for (int r = 0; r < d.rows; ++r) rows.push_back(d.ptr<uchar>(r));
  }
  if (rows.empty()) throw Error("vocabulary training: the training images have no descriptors");
  // With one image every word is in every image: all IDF weights would be 0.
  if (descriptors_per_image.size() < 2)
    throw Error("vocabulary training: needs at least 2 images (IDF weights are log(images / images with the word))");
  Vocabulary v = VocabularyBuilder(rows, o).build();
  // IDF over the training images: log(N / images holding the word).
  const int n_images = static_cast<int>(descriptors_per_image.size());
  v.training_images_ = n_images;
  std::vector<int> images_with(v.num_words(), 0), last_image(v.num_words(), -1);
  for (int i = 0; i < n_images; ++i) {
    const cv::Mat& d = descriptors_per_image[i];
    for (int r = 0; r < d.rows; ++r) {
      const WordId w = v.word_of(d.ptr<uchar>(r));
      if (last_image[w] != i) last_image[w] = i, ++images_with[w];
    }
  }
  v.word_weight_.resize(v.num_words());
  for (int w = 0; w < v.num_words(); ++w)
    v.word_weight_[w] = static_cast<float>(std::log(static_cast<double>(n_images) / std::max(1, images_with[w])));
  return v;
}

NodeId Vocabulary::leaf_of(const uchar* d) const {
  NodeId n = 0;
  while (n_children_[n] > 0) {
    NodeId best = first_child_[n];
    int best_d = std::numeric_limits<int>::max();
    for (NodeId c = first_child_[n]; c < first_child_[n] + n_children_[n]; ++c) {
      const int dist = hamming(d, &desc_[static_cast<size_t>(c) * kDescBytes]);
      if (dist < best_d) best_d = dist, best = c;
    }
    n = best;
  }
  return n;
}

WordId Vocabulary::word_of(const uchar* descriptor) const {
  SEAMESH_CHECK(!empty(), "word_of on an empty vocabulary");
  return node_word_[leaf_of(descriptor)];
}

void Vocabulary::transform(const cv::Mat& descriptors, BowVector& bow) const {
  FeatureVector unused;
  transform(descriptors, bow, unused, -1);
}

void Vocabulary::transform(const cv::Mat& descriptors, BowVector& bow, FeatureVector& features,
                           int direct_levels_up) const {
  bow.entries.clear();
  features.entries.clear();
  check_descriptors(descriptors, "vocabulary transform");
  if (empty() || descriptors.empty()) return;
  const bool direct = direct_levels_up >= 0;
  const int target_depth = std::max(0, levels_ - direct_levels_up);
  std::vector<std::pair<WordId, float>> tf;
  tf.reserve(descriptors.rows);
  std::vector<std::pair<NodeId, int>> grouped;
  if (direct) grouped.reserve(descriptors.rows);
  for (int r = 0; r < descriptors.rows; ++r) {
    NodeId n = leaf_of(descriptors.ptr<uchar>(r));
    const WordId w = node_word_[n];
    if (word_weight_[w] > 0) tf.emplace_back(w, word_weight_[w]);
    if (direct) {
      while (depth_[n] > target_depth) n = parent_[n];
      grouped.emplace_back(n, r);
    }
  }
  std::sort(tf.begin(), tf.end());
  double sum = 0;
  for (const auto& [w, x] : tf) {
    if (!bow.entries.empty() && bow.entries.back().first == w)
      bow.entries.back().second += x;
    else
      bow.entries.emplace_back(w, x);
    sum += x;
  }
  if (sum > 0)
    for (auto& e : bow.entries) e.second = static_cast<float>(e.second / sum);
  if (direct) {
    std::sort(grouped.begin(), grouped.end());
    for (const auto& [n, r] : grouped) {
      if (features.entries.empty() || features.entries.back().first != n) features.entries.emplace_back(n, std::vector<int>{});
      features.entries.back().second.push_back(r);
    }
  }
}

double Vocabulary::score(const BowVector& a, const BowVector& b) {
  // For L1-normalised non-negative vectors, 1 - |a - b|_1 / 2 equals the sum
  // over common words of min(a_w, b_w): words in one vector only add nothing.
  double s = 0;
  auto i = a.entries.begin(), j = b.entries.begin();
  while (i != a.entries.end() && j != b.entries.end()) {
    if (i->first < j->first)
      ++i;
    else if (j->first < i->first)
      ++j;
    else {
      s += std::min(i->second, j->second);
      ++i, ++j;
    }
  }
  return std::clamp(s, 0.0, 1.0);
}

void Vocabulary::save(const std::string& path) const {
  if (empty()) throw IoError(fmt::format("cannot save an empty vocabulary to '{}'", path));
  std::string s(kMagic, kMagic + 8);
  put_u32(s, kFormatVersion);
  put_u32(s, static_cast<uint32_t>(k_));
  put_u32(s, static_cast<uint32_t>(levels_));
  put_u32(s, static_cast<uint32_t>(training_images_));
  put_u32(s, static_cast<uint32_t>(num_nodes()));
  put_u32(s, static_cast<uint32_t>(num_words()));
  s.append(reinterpret_cast<const char*>(n_children_.data()), n_children_.size());
  s.append(reinterpret_cast<const char*>(desc_.data()), desc_.size());
  for (float w : word_weight_) {
    uint32_t bits;
    std::memcpy(&bits, &w, 4);
    put_u32(s, bits);
  }
  put_u64(s, fnv1a(s.data(), s.size()));
  write_file_atomic(path, s);
}

Vocabulary Vocabulary::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const bool exists = std::filesystem::exists(path);
    throw IoError(fmt::format("vocabulary '{}' {}", path, exists ? "cannot be read" : "does not exist"));
  }
  const std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto bad = [&](const std::string& why) { return IoError(fmt::format("vocabulary '{}': {}", path, why)); };
  if (s.size() < kHeaderBytes) throw bad(fmt::format("truncated ({} bytes, shorter than the header)", s.size()));
  if (std::memcmp(s.data(), kMagic, 8) != 0) throw bad("not a seamesh vocabulary (wrong magic)");
  const uint32_t version = get_u32(&s[8]);
  if (version != kFormatVersion)
    throw bad(fmt::format("format version {} is not the supported {}", version, kFormatVersion));
  Vocabulary v;
  const uint32_t k = get_u32(&s[12]), levels = get_u32(&s[16]), images = get_u32(&s[20]);
  const uint32_t n = get_u32(&s[24]), words = get_u32(&s[28]);
  if (k < 2 || k > 64 || levels < 1 || levels > 8)
    throw bad(fmt::format("k = {} or levels = {} out of range", k, levels));
  if (n < 1 || n > 200'000'000u || words < 1 || words > n)
    throw bad(fmt::format("inconsistent sizes: {} nodes, {} words", n, words));
  const size_t expected = kHeaderBytes + size_t{n} * (1 + kDescBytes) + size_t{words} * 4 + 8;
  if (s.size() != expected)
    throw bad(fmt::format("{} ({} bytes where {} nodes and {} words take {})",
                          s.size() < expected ? "truncated" : "trailing bytes", s.size(), n, words, expected));
  if (get_u64(&s[expected - 8]) != fnv1a(s.data(), expected - 8)) throw bad("checksum mismatch (corrupted)");
  v.k_ = static_cast<int>(k);
  v.levels_ = static_cast<int>(levels);
  v.training_images_ = static_cast<int>(images);
  const char* p = s.data() + kHeaderBytes;
  v.n_children_.assign(p, p + n);
  p += n;
  v.desc_.assign(p, p + size_t{n} * kDescBytes);
  p += size_t{n} * kDescBytes;
  v.parent_.assign(n, 0);
  v.first_child_.assign(n, 0);
  uint64_t next = 1;
  for (uint32_t i = 0; i < n; ++i) {
    if (i > 0 && next <= i) throw bad(fmt::format("node {} is not reachable from the root", i));
    const uint32_t c = v.n_children_[i];
    if (c > k) throw bad(fmt::format("node {} has {} children, more than k = {}", i, c, k));
    if (c > 0 && next + c > n) throw bad(fmt::format("node {}'s children run past the {} nodes", i, n));
    if (c > 0) v.first_child_[i] = static_cast<uint32_t>(next);
    for (uint32_t j = 0; j < c; ++j) v.parent_[next + j] = i;
    next += c;
  }
  if (next != n) throw bad(fmt::format("the tree links {} of its {} nodes", next, n));
  v.index_words();
  if (static_cast<uint32_t>(v.num_words()) != words)
    throw bad(fmt::format("the tree has {} leaves but the header says {} words", v.num_words(), words));
  for (uint32_t i = 0; i < n; ++i)
    if (v.depth_[i] > levels) throw bad(fmt::format("node {} is deeper than the {} levels", i, levels));
  v.word_weight_.resize(words);
  for (uint32_t w = 0; w < words; ++w) {
    const uint32_t bits = get_u32(p + 4 * size_t{w});
    float x;
    std::memcpy(&x, &bits, 4);
    if (!std::isfinite(x) || x < 0) throw bad(fmt::format("word {} has weight {}", w, x));
    v.word_weight_[w] = x;
  }
  return v;
}

std::string default_vocabulary_path() {
  namespace fs = std::filesystem;
  const char* env = std::getenv("SEAMESH_VOCABULARY");
  if (env && *env) return env;
  const char* file = "seamesh_orb.vocab";
  std::vector<fs::path> candidates;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) candidates.push_back(exe.parent_path().parent_path() / "share" / "seamesh" / file);
  // A build tree's binary takes the source tree's file before an install's,
  // which may be older.
#ifdef SEAMESH_VOCABULARY_SOURCE_DIR
  candidates.push_back(fs::path(SEAMESH_VOCABULARY_SOURCE_DIR) / file);
#endif
#ifdef SEAMESH_VOCABULARY_INSTALL_DIR
  candidates.push_back(fs::path(SEAMESH_VOCABULARY_INSTALL_DIR) / file);
#endif
  for (const auto& c : candidates)
    if (fs::is_regular_file(c, ec)) return c.string();
  return "";
}

}  // namespace seamesh::tracking
