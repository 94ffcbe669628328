// A lock-free latest-value buffer for one writer and one reader (triple buffering): the writer
// fills its back buffer in place and publishes it; the reader takes the newest published value.
// Neither blocks; no allocation after construction (the three values are built by the caller's
// factory, so sized types such as Snapshot are allocated once).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace graspd::engine {

template <class T>
class Latest {
 public:
  explicit Latest(const T& prototype) : buffers_{prototype, prototype, prototype} {}

  /// The writer's buffer, to fill in place before `publish`.
  T& back() { return buffers_[back_]; }
  /// Makes the back buffer the newest value.
  void publish() {
    const std::uint8_t old = middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = old & kIndex;
  }

  /// Takes the newest value if one was published since the last call; returns false otherwise
  /// (then `front()` still holds the previous value).
  bool update() {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    const std::uint8_t old = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = old & kIndex;
    return true;
  }
  /// The reader's current value.
  const T& front() const { return buffers_[front_]; }

 private:
  static constexpr std::uint8_t kIndex = 3, kFresh = 4;
  std::array<T, 3> buffers_;
  std::uint8_t back_ = 0;                 // writer only
  std::atomic<std::uint8_t> middle_{1};   // shared
  std::uint8_t front_ = 2;                // reader only
};

}  // namespace graspd::engine
