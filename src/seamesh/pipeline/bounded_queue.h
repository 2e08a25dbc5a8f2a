#pragma once
// A bounded multi-producer queue with back-pressure by dropping: push() on a
// full queue drops the OLDEST item (a real-time system wants the newest frame)
// and reports it, so memory never grows when a stage falls behind.
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>

namespace seamesh {

template <typename T>
class BoundedQueue {
 public:
  explicit BoundedQueue(size_t capacity) : capacity_(capacity) {}

  // Returns true when an older item was dropped to make room.
  bool push(T item) {
    std::lock_guard<std::mutex> lock(m_);
    bool dropped = false;
    if (q_.size() >= capacity_) {
      q_.pop_front();
      dropped = true;
    }
    q_.push_back(std::move(item));
    cv_.notify_one();
    return dropped;
  }

  // Blocks until an item arrives or the queue is closed and empty (nullopt).
  std::optional<T> pop() {
    std::unique_lock<std::mutex> lock(m_);
    cv_.wait(lock, [&] { return !q_.empty() || closed_; });
    if (q_.empty()) return std::nullopt;
    T item = std::move(q_.front());
    q_.pop_front();
    return item;
  }

  // No more pushes; pop() drains what is left, then returns nullopt.
  void close() {
    std::lock_guard<std::mutex> lock(m_);
    closed_ = true;
    cv_.notify_all();
  }

 private:
  size_t capacity_;
  std::deque<T> q_;
  bool closed_ = false;
  std::mutex m_;
  std::condition_variable cv_;
};

}  // namespace seamesh
