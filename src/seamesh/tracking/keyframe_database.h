#pragma once
// The inverted file of the keyframes' bag-of-words vectors: for each word,
// the keyframes holding it with their weight. A query scores only the
// keyframes that share a word with it, so its cost grows with the lengths of
// the query's word lists, not with a pass over every keyframe.
// Thread-safe: every member takes the database's own mutex, so the tracker
// and a loop-closing thread may add, erase and query at the same time.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <unordered_map>
#include <vector>

#include "seamesh/tracking/vocabulary.h"

namespace seamesh::tracking {

struct PlaceCandidate {
  int keyframe_id;
  int common_words;  // words the keyframe shares with the query
  double score;      // Vocabulary::score of the two vectors, in [0, 1]
};

class KeyFrameDatabase {
 public:
  // Adds a keyframe's vector (as Vocabulary::transform gives it: sorted by
  // word, weights > 0), replacing an existing entry of that id.
  void add(int keyframe_id, const BowVector& bow);
  void erase(int keyframe_id);  // no-op when absent
  size_t size() const;
  void clear();

  // Keyframes sharing words with q and accepted by `accept` (may be empty:
  // all), keeping those with common_words >= min_common_ratio * (max
  // common_words among the accepted), and score >= min_score; sorted by
  // score, best first (ties: lower id first); at most max_results (<= 0: all).
  // `accept` is called with the database's mutex held: it must not call back
  // into the database.
  std::vector<PlaceCandidate> query(const BowVector& q, const std::function<bool(int)>& accept,
                                    double min_common_ratio = 0.8, double min_score = 0.0, int max_results = 0) const;

  // The stored vector of a keyframe; nullptr when absent. The vector is not
  // copied and stays valid (and unchanged) until erase() or add() of that id
  // (or clear()); other keyframes' add/erase/query do not touch it, so a
  // caller may read it without a lock as long as no thread erases or
  // re-adds that id meanwhile. bow_copy() is the safe form when one might.
  const BowVector* bow(int keyframe_id) const;
  std::optional<BowVector> bow_copy(int keyframe_id) const;

 private:
  struct Posting {
    uint32_t slot;
    float weight;
  };
  void erase_locked(int keyframe_id);

  mutable std::mutex mutex_;
  std::unordered_map<int, uint32_t> slot_of_;          // keyframe id -> slot
  std::vector<int> id_of_slot_;                        // -1: free
  std::vector<std::unique_ptr<BowVector>> bow_of_slot_;
  std::vector<uint32_t> free_slots_;
  std::vector<std::vector<Posting>> postings_;         // by word id
  // Per-query scratch, indexed by slot and reset after each query (guarded by
  // mutex_); score and count side by side, one cache line per posting.
  struct Accumulator {
    float score = 0.f;
    int common = 0;
  };
  mutable std::vector<Accumulator> acc_;
  mutable std::vector<uint32_t> touched_;
};

}  // namespace seamesh::tracking
