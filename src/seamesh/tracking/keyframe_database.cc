#include "seamesh/tracking/keyframe_database.h"

#include <algorithm>
#include <cmath>

namespace seamesh::tracking {

void KeyFrameDatabase::add(int keyframe_id, const BowVector& bow) {
  std::lock_guard<std::mutex> lock(mutex_);
  erase_locked(keyframe_id);
  uint32_t slot;
  if (!free_slots_.empty()) {
    slot = free_slots_.back();
    free_slots_.pop_back();
  } else {
    slot = static_cast<uint32_t>(id_of_slot_.size());
    id_of_slot_.push_back(-1);
    bow_of_slot_.emplace_back();
    acc_.emplace_back();
  }
  id_of_slot_[slot] = keyframe_id;
  bow_of_slot_[slot] = std::make_unique<BowVector>(bow);
  slot_of_[keyframe_id] = slot;
  for (const auto& [w, x] : bow.entries) {
    if (w >= postings_.size()) postings_.resize(static_cast<size_t>(w) + 1);
    postings_[w].push_back(Posting{slot, x});
  }
}

void KeyFrameDatabase::erase(int keyframe_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  erase_locked(keyframe_id);
}

void KeyFrameDatabase::erase_locked(int keyframe_id) {
  auto it = slot_of_.find(keyframe_id);
  if (it == slot_of_.end()) return;
  const uint32_t slot = it->second;
  for (const auto& e : bow_of_slot_[slot]->entries) {
    auto& list = postings_[e.first];
    for (size_t i = 0; i < list.size(); ++i)
      if (list[i].slot == slot) {
        list[i] = list.back();
        list.pop_back();
        break;
      }
  }
  bow_of_slot_[slot].reset();
  id_of_slot_[slot] = -1;
  free_slots_.push_back(slot);
  slot_of_.erase(it);
}

size_t KeyFrameDatabase::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return slot_of_.size();
}

void KeyFrameDatabase::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  slot_of_.clear();
  id_of_slot_.clear();
  bow_of_slot_.clear();
  free_slots_.clear();
  postings_.clear();
  acc_.clear();
  touched_.clear();
}

std::vector<PlaceCandidate> KeyFrameDatabase::query(const BowVector& q, const std::function<bool(int)>& accept,
                                                    double min_common_ratio, double min_score,
                                                    int max_results) const {
  std::lock_guard<std::mutex> lock(mutex_);
  // One pass over the query's word lists accumulates, per keyframe, the
  // common words and the L1 score (the sum of min(q_w, kf_w) over common
  // words: see Vocabulary::score) in dense scratch arrays indexed by slot.
  touched_.clear();
  for (const auto& [w, qx] : q.entries) {
    if (w >= postings_.size()) continue;
    for (const Posting& p : postings_[w]) {
      Accumulator& a = acc_[p.slot];
      if (a.common == 0) touched_.push_back(p.slot);
      ++a.common;
      a.score += std::min(qx, p.weight);
    }
  }
  // The accepted ones' largest count first, then the candidates that pass.
  size_t n_accepted = 0;
  int max_common = 0;
  for (size_t i = 0; i < touched_.size(); ++i) {
    const uint32_t slot = touched_[i];
    if (accept && !accept(id_of_slot_[slot])) {
      acc_[slot] = Accumulator{};
      continue;
    }
    max_common = std::max(max_common, acc_[slot].common);
    touched_[n_accepted++] = slot;
  }
  const double min_common = min_common_ratio * max_common;
  std::vector<PlaceCandidate> out;
  for (size_t i = 0; i < n_accepted; ++i) {
    const uint32_t slot = touched_[i];
    const double score = std::clamp(static_cast<double>(acc_[slot].score), 0.0, 1.0);
    if (acc_[slot].common >= min_common && score >= min_score)
      out.push_back(PlaceCandidate{id_of_slot_[slot], acc_[slot].common, score});
    acc_[slot] = Accumulator{};
  }
  auto better = [](const PlaceCandidate& a, const PlaceCandidate& b) {
    return a.score != b.score ? a.score > b.score : a.keyframe_id < b.keyframe_id;
  };
  if (max_results > 0 && static_cast<size_t>(max_results) < out.size()) {
    std::partial_sort(out.begin(), out.begin() + max_results, out.end(), better);
    out.resize(max_results);
  } else {
    std::sort(out.begin(), out.end(), better);
  }
  return out;
}

const BowVector* KeyFrameDatabase::bow(int keyframe_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = slot_of_.find(keyframe_id);
  return it == slot_of_.end() ? nullptr : bow_of_slot_[it->second].get();
}

std::optional<BowVector> KeyFrameDatabase::bow_copy(int keyframe_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = slot_of_.find(keyframe_id);
  if (it == slot_of_.end()) return std::nullopt;
  return *bow_of_slot_[it->second];
}

}  // namespace seamesh::tracking
