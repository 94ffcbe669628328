// The command mailbox of a session: a bounded lock-free multi-producer multi-consumer queue
// (Dmitry Vyukov's bounded MPMC queue). Network threads push, the loop thread pops; neither
// blocks nor allocates after construction. try_push returns false when full (the server then
// answers "busy").
#pragma once

#include <atomic>
#include <cstddef>
#include <memory>
#include <new>
#include <type_traits>

namespace graspd::engine {

template <class T>
class BoundedQueue {
  static_assert(std::is_trivially_copyable_v<T>, "the mailbox holds plain data");

 public:
  /// `capacity` is rounded up to a power of two (at least 2).
  explicit BoundedQueue(std::size_t capacity) {
    std::size_t n = 2;
    while (n < capacity) n <<= 1;
    mask_ = n - 1;
    cells_ = std::make_unique<Cell[]>(n);
    for (std::size_t i = 0; i < n; ++i) cells_[i].sequence.store(i, std::memory_order_relaxed);
  }
  BoundedQueue(const BoundedQueue&) = delete;
  BoundedQueue& operator=(const BoundedQueue&) = delete;

  std::size_t capacity() const { return mask_ + 1; }

  bool try_push(const T& value) {
    std::size_t pos = enqueue_.load(std::memory_order_relaxed);
    for (;;) {
      Cell& cell = cells_[pos & mask_];
      const std::size_t seq = cell.sequence.load(std::memory_order_acquire);
      const auto diff = static_cast<std::ptrdiff_t>(seq) - static_cast<std::ptrdiff_t>(pos);
      if (diff == 0) {
        if (enqueue_.compare_exchange_weak(pos, pos + 1, std::memory_order_relaxed)) {
          cell.value = value;
          cell.sequence.store(pos + 1, std::memory_order_release);
          return true;
        }
      } else if (diff < 0) {
        return false;  // full
      } else {
        pos = enqueue_.load(std::memory_order_relaxed);
      }
    }
  }

  bool try_pop(T& out) {
    std::size_t pos = dequeue_.load(std::memory_order_relaxed);
    for (;;) {
      Cell& cell = cells_[pos & mask_];
      const std::size_t seq = cell.sequence.load(std::memory_order_acquire);
      const auto diff = static_cast<std::ptrdiff_t>(seq) - static_cast<std::ptrdiff_t>(pos + 1);
      if (diff == 0) {
        if (dequeue_.compare_exchange_weak(pos, pos + 1, std::memory_order_relaxed)) {
          out = cell.value;
          cell.sequence.store(pos + mask_ + 1, std::memory_order_release);
          return true;
        }
      } else if (diff < 0) {
        return false;  // empty
      } else {
        pos = dequeue_.load(std::memory_order_relaxed);
      }
    }
  }

 private:
  struct Cell {
    std::atomic<std::size_t> sequence{0};
    T value{};
  };
  static constexpr std::size_t kLine = 64;
  std::unique_ptr<Cell[]> cells_;
  std::size_t mask_ = 0;
  alignas(kLine) std::atomic<std::size_t> enqueue_{0};
  alignas(kLine) std::atomic<std::size_t> dequeue_{0};
};

/// A single-producer single-consumer ring of fixed-width rows of doubles (the recording rows the
/// loop hands to the server). Preallocated; push fails (and the caller counts) when full.
class RowQueue {
 public:
  RowQueue(std::size_t width, std::size_t capacity_rows)
      : width_(width), capacity_(capacity_rows), values_(std::make_unique<double[]>(width * capacity_rows)) {}
  std::size_t width() const { return width_; }
  std::size_t capacity() const { return capacity_; }

  bool try_push(const double* row) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    if (head - tail >= capacity_) return false;
    double* dst = &values_[(head % capacity_) * width_];
    for (std::size_t i = 0; i < width_; ++i) dst[i] = row[i];
    head_.store(head + 1, std::memory_order_release);
    return true;
  }
  /// Copies the oldest row into `out` (width() values).
  bool try_pop(double* out) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t head = head_.load(std::memory_order_acquire);
    if (tail == head) return false;
    const double* src = &values_[(tail % capacity_) * width_];
    for (std::size_t i = 0; i < width_; ++i) out[i] = src[i];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

 private:
  std::size_t width_, capacity_;
  std::unique_ptr<double[]> values_;
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
};

/// A single-producer single-consumer ring of plain values (events).
template <class T>
class SpscQueue {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  explicit SpscQueue(std::size_t capacity) : capacity_(capacity), values_(std::make_unique<T[]>(capacity)) {}
  bool try_push(const T& v) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= capacity_) return false;
    values_[head % capacity_] = v;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }
  bool try_pop(T& out) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    out = values_[tail % capacity_];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

 private:
  std::size_t capacity_;
  std::unique_ptr<T[]> values_;
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
};

}  // namespace graspd::engine
