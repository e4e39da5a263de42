#pragma once
// A bounded, closable queue between pipeline stages: push blocks while the queue is full, pop
// blocks while it is empty, close() wakes everyone (pop then drains what is left and returns
// nullopt at the end). No polling: waits are on condition variables. has_waiting() is a flag
// that is true exactly while an item waits (kept under the queue's lock), for a consumer's long
// work that should yield to a newer item (local BA yields to a newer keyframe).
#include <atomic>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>

namespace sp {

template <class T>
class BoundedQueue {
 public:
  explicit BoundedQueue(std::size_t capacity) : capacity_(capacity == 0 ? 1 : capacity) {}

  // False when the queue was closed (the item is dropped).
  bool push(T item) {
    std::unique_lock lock(mutex_);
    not_full_.wait(lock, [&] { return closed_ || items_.size() < capacity_; });
    if (closed_) return false;
    items_.push_back(std::move(item));
    waiting_ = true;
    not_empty_.notify_one();
    return true;
  }

  std::optional<T> pop() {
    std::unique_lock lock(mutex_);
    not_empty_.wait(lock, [&] { return closed_ || !items_.empty(); });
    if (items_.empty()) return std::nullopt;
    T item = std::move(items_.front());
    items_.pop_front();
    waiting_ = !items_.empty();
    not_full_.notify_one();
    return item;
  }

  void close() {
    std::lock_guard lock(mutex_);
    closed_ = true;
    not_empty_.notify_all();
    not_full_.notify_all();
  }

  std::size_t size() const {
    std::lock_guard lock(mutex_);
    return items_.size();
  }

  const std::atomic<bool>& has_waiting() const { return waiting_; }

 private:
  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable not_empty_, not_full_;
  std::deque<T> items_;
  bool closed_ = false;
  std::atomic<bool> waiting_{false};
};

}  // namespace sp
