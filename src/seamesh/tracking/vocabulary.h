#pragma once
// A vocabulary tree over 256-bit ORB descriptors, in the manner of DBoW2:
// hierarchical k-majority clustering (k-means++ seeding with Hamming
// distance, bitwise-majority centroids) with branching k and depth L. The
// leaves are the words, weighted by their inverse document frequency in the
// training images. An image becomes an L1-normalised TF-IDF BowVector, and a
// FeatureVector (the direct index) groups its features by a tree node a few
// levels above the leaves, so a matcher only compares features under the same
// node.
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

namespace seamesh::tracking {

using WordId = uint32_t;
using NodeId = uint32_t;

// Sorted by word id; weights sum to 1 (L1), all > 0. Empty when no feature
// fell on a word with a positive weight.
struct BowVector {
  std::vector<std::pair<WordId, float>> entries;
};

// Sorted by node id: the feature (row) indices under each node of the
// direct-index level, each list ascending.
struct FeatureVector {
  std::vector<std::pair<NodeId, std::vector<int>>> entries;
};

struct VocabularyTrainOptions {
  int k = 10;               // branching factor, [2, 64]
  int levels = 4;           // depth of the tree (the words are at this depth at most), [1, 8]
  int max_iterations = 10;  // k-majority iterations per node, [1, 100]
  uint64_t seed = 1;        // k-means++ seeding; the same seed and input give the same tree
  // Throws seamesh::Error naming the bad field.
  void check() const;
};

class Vocabulary {
 public:
  Vocabulary();  // empty: no words; transform() of anything gives empty vectors

  // Trains on the descriptors of each training image (CV_8U, N x 32, one row
  // per feature; an empty Mat is an image without features). Deterministic
  // for a given seed and input. Throws seamesh::Error when an image's
  // descriptors are not CV_8U N x 32, when there are no descriptors at all,
  // or fewer than 2 images.
  static Vocabulary train(const std::vector<cv::Mat>& descriptors_per_image, const VocabularyTrainOptions& o);
  // Throws seamesh::IoError naming the file when it is missing, unreadable,
  // truncated, of the wrong magic or version, or inconsistent.
  static Vocabulary load(const std::string& path);
  // Compact little-endian binary with a magic, a version and a checksum,
  // written atomically. Throws seamesh::IoError naming the file.
  void save(const std::string& path) const;

  bool empty() const { return word_node_.empty(); }
  int num_words() const { return static_cast<int>(word_node_.size()); }
  int num_nodes() const { return static_cast<int>(parent_.size()); }
  int branching() const { return k_; }
  int levels() const { return levels_; }
  int training_images() const { return training_images_; }
  // The IDF weight of a word: log(training images / images holding it).
  float word_weight(WordId w) const { return word_weight_[w]; }
  // The direct-index level ORB-SLAM2 uses for its k=10, L=6 tree (4 levels
  // up, i.e. depth 2, ~100 nodes), expressed for this tree: levels() - 2.
  int default_direct_levels_up() const { return levels_ > 2 ? levels_ - 2 : 0; }

  // The word of one descriptor (32 bytes), found by descending to the
  // nearest child at each level. The vocabulary must not be empty.
  WordId word_of(const uchar* descriptor) const;
  // The BoW vector of an image's descriptors (CV_8U N x 32, possibly empty),
  // and the direct index: features grouped by the node at depth
  // levels() - direct_levels_up on their word's path (the word itself when it
  // is shallower; 0: the word; >= levels(): one group, the root; negative:
  // no direct index, `features` is left empty). Every feature is in the
  // direct index, also those on a word of weight 0 (which the BowVector
  // leaves out). Throws seamesh::Error when descriptors is not CV_8U x 32.
  void transform(const cv::Mat& descriptors, BowVector& bow, FeatureVector& features, int direct_levels_up) const;
  void transform(const cv::Mat& descriptors, BowVector& bow) const;
  // L1 score of two L1-normalised vectors: 1 - 0.5 * |a - b|_1, in [0, 1]
  // (1: the same vector; 0: no common word).
  static double score(const BowVector& a, const BowVector& b);

 private:
  // The tree, flattened breadth first: node 0 is the root and the children of
  // a node are contiguous, [first_child_, first_child_ + n_children_).
  int k_ = 0, levels_ = 0, training_images_ = 0;
  std::vector<uint8_t> desc_;          // 32 bytes per node (the root's unused)
  std::vector<uint32_t> parent_;       // the root's: itself
  std::vector<uint32_t> first_child_;  // 0 for leaves
  std::vector<uint8_t> n_children_;
  std::vector<uint8_t> depth_;         // root 0
  std::vector<WordId> node_word_;      // kNoWord for inner nodes
  std::vector<NodeId> word_node_;
  std::vector<float> word_weight_;

  static constexpr WordId kNoWord = 0xffffffffu;
  NodeId leaf_of(const uchar* descriptor) const;
  void index_words();  // node_word_, word_node_ and depth_ from the structure
  friend class VocabularyBuilder;
};

// The vocabulary that ships with seamesh (seamesh_orb.vocab), or the empty
// string when none is found. Looked for in order: $SEAMESH_VOCABULARY when
// set (used as given, even when missing, so a typo is reported by load());
// <dir of the running binary>/../share/seamesh/ (an install); the source
// tree's data/vocabulary/ (a build tree); the install prefix's
// share/seamesh/ configured at build time (a binary copied elsewhere).
std::string default_vocabulary_path();

}  // namespace seamesh::tracking
