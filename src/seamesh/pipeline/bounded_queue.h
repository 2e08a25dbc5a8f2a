#pragma once
// A bounded multi-producer queue with back-pressure by dropping: push() on a
// full queue drops the OLDEST droppable item (a real-time system wants the
// newest frame) and hands it back, so memory stays bounded when a stage falls
// behind and the caller can count what was dropped and why.
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>

namespace seamesh {

template <typename T>
class BoundedQueue {
 public:
  // may_drop: which items may be dropped to make room (default: all). Items
  // that may not be dropped are always queued, over the capacity if need be,
  // so the capacity bounds the droppable items only.
  explicit BoundedQueue(size_t capacity, std::function<bool(const T&)> may_drop = {})
      : capacity_(capacity), may_drop_(std::move(may_drop)) {}

  // Queues `item`; returns the item dropped to make room, if one was: the
  // oldest droppable queued item, or `item` itself when it is droppable and
  // no queued one is.
  std::optional<T> push(T item) {
    std::lock_guard<std::mutex> lock(m_);
    std::optional<T> dropped;
    if (q_.size() >= capacity_) {
      auto it = q_.begin();
      if (may_drop_)
        while (it != q_.end() && !may_drop_(*it)) ++it;
      if (it != q_.end()) {
        dropped = std::move(*it);
        q_.erase(it);
      } else if (may_drop_(item)) {
        return item;
      }
    }
    q_.push_back(std::move(item));
    cv_.notify_one();
    return dropped;
  }

  // Queues `item`, waiting while the queue is full: back-pressure without
  // dropping. Returns false (item discarded) when the queue was closed.
  bool push_wait(T item) {
    std::unique_lock<std::mutex> lock(m_);
    not_full_.wait(lock, [&] { return q_.size() < capacity_ || closed_; });
    if (closed_) return false;
    q_.push_back(std::move(item));
    cv_.notify_one();
    return true;
  }

  // Blocks until an item arrives or the queue is closed and empty (nullopt).
  std::optional<T> pop() {
    std::unique_lock<std::mutex> lock(m_);
    cv_.wait(lock, [&] { return !q_.empty() || closed_; });
    if (q_.empty()) return std::nullopt;
    T item = std::move(q_.front());
    q_.pop_front();
    not_full_.notify_one();
    return item;
  }

  // Items queued now.
  size_t size() const {
    std::lock_guard<std::mutex> lock(m_);
    return q_.size();
  }

  // No more pushes; pop() drains what is left, then returns nullopt.
  void close() {
    std::lock_guard<std::mutex> lock(m_);
    closed_ = true;
    cv_.notify_all();
    not_full_.notify_all();
  }

 private:
  size_t capacity_;
  std::function<bool(const T&)> may_drop_;
  std::deque<T> q_;
  bool closed_ = false;
  mutable std::mutex m_;
  std::condition_variable cv_, not_full_;
};

}  // namespace seamesh
