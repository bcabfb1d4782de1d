// Hand-off primitives between the simulation loop and other threads. The
// loop side never blocks: it uses the Try* calls, which give up at once when
// the other side holds the box, and keeps what it had.
//
//   TryLockBox<T>  one value, newest wins (commands in, snapshots out).
//   SpscQueue<T>   single producer, single consumer, fixed capacity, lock
//                  free; for events that must not be merged (CAN frames,
//                  violations). Allocates only in its constructor.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <new>
#include <optional>
#include <type_traits>

#include "selene/runtime/check.h"

namespace selene {

template <typename T>
class TryLockBox {
  static_assert(std::is_copy_assignable_v<T>);

 public:
  TryLockBox() = default;
  explicit TryLockBox(const T& initial) : value_(initial) {}

  // Non-loop side: may wait for the lock.
  void Set(const T& value) {
    std::lock_guard<std::mutex> lock(mutex_);
    value_ = value;
    ++version_;
  }
  T Get(uint64_t* version = nullptr) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (version) *version = version_;
    return value_;
  }

  // Loop side: never waits. Return false when the other side holds the lock.
  bool TrySet(const T& value) {
    std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return false;
    value_ = value;
    ++version_;
    return true;
  }
  bool TryGet(T* out, uint64_t* version = nullptr) const {
    std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return false;
    *out = value_;
    if (version) *version = version_;
    return true;
  }

 private:
  mutable std::mutex mutex_;
  T value_{};
  uint64_t version_ = 0;  // number of Set/TrySet calls that stored a value
};

template <typename T>
class SpscQueue {
  static_assert(std::is_nothrow_copy_assignable_v<T> || std::is_nothrow_move_assignable_v<T>);

 public:
  // capacity is rounded up to a power of two.
  explicit SpscQueue(size_t capacity) {
    SELENE_THROW_UNLESS(capacity > 0 && capacity <= (size_t{1} << 30), "queue capacity {} out of range",
                        capacity);
    size_t c = 1;
    while (c < capacity) c <<= 1;
    mask_ = c - 1;
    slots_ = std::make_unique<T[]>(c);
  }

  size_t capacity() const { return mask_ + 1; }

  // Producer only. False when full (the caller counts the drop).
  bool TryPush(const T& value) {
    const size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_cache_ > mask_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head - tail_cache_ > mask_) return false;
    }
    slots_[head & mask_] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  // Consumer only. False when empty.
  bool TryPop(T* out) {
    const size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail == head_cache_) return false;
    }
    *out = std::move(slots_[tail & mask_]);
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  // Approximate when called concurrently.
  size_t SizeApprox() const {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }

 private:
  static constexpr size_t kLine = 64;
  std::unique_ptr<T[]> slots_;
  size_t mask_ = 0;
  alignas(kLine) std::atomic<size_t> head_{0};  // written by the producer
  size_t tail_cache_ = 0;                       // producer's view of tail_
  alignas(kLine) std::atomic<size_t> tail_{0};  // written by the consumer
  size_t head_cache_ = 0;                       // consumer's view of head_
};

}  // namespace selene
