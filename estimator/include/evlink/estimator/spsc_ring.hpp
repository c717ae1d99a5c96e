// Lock-free bounded single-producer / single-consumer queue: the "shared circular buffer" between
// the tracking and the decoding threads.
//
// The GA-UKF paper (Sec. "Proposed approach", the paragraph "Our overall approach is shown in
// Fig. ...") passes the binary data extracted from the tracked ROI to the decoding node through a
// shared buffer, so that tracking and decoding run at the same time. A 4 ms packet must be handled
// within 4 ms (the paper's real-time threshold), so the producer (tracker) never blocks: when the
// decoder falls behind, push() drops what does not fit and counts it in dropped().
//
// Algorithm: a power-of-two array with two monotonically increasing 64-bit positions. `tail_` is
// written only by the producer, `head_` only by the consumer; each side reads the other's position
// with acquire and publishes its own with release:
//   producer: write slots [tail, tail+n)  → tail_.store(tail+n, release)
//   consumer: tail_.load(acquire) ≥ head+n → read slots [head, head+n) → head_.store(head+n, release)
//   producer: head_.load(acquire) before reusing a slot, so the consumer's reads happen-before the
//             producer's overwrite.
// Each side also keeps a private copy of the other's position and refreshes it only when the ring
// looks full (producer) or empty (consumer), so the shared cache lines are touched about once per
// batch rather than once per element. 64-bit positions do not wrap in practice (2^64 elements).
//
// close() is the producer's last word: after it the consumer drains the remaining elements and then
// finished() becomes true.
#pragma once

#include <algorithm>
#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <type_traits>
#include <vector>

#include "evlink/core/error.hpp"

namespace evlink::estimator {

/// Alignment that keeps the producer's and the consumer's indices in different cache lines. 128
/// rather than 64 bytes: x86 prefetches 64-byte lines in pairs, and some aarch64 cores use 128-byte
/// lines. (std::hardware_destructive_interference_size is avoided: GCC warns that it is ABI-unstable.)
inline constexpr std::size_t kCacheLineBytes = 128;

/// Bounded lock-free queue for exactly one producer thread and one consumer thread.
///
/// Producer-side calls: try_push, push, close. Consumer-side calls: try_pop, finished. Any thread:
/// capacity, size_approx, closed, dropped, pushed, popped (counters are exact once both threads
/// have stopped, approximate while they run).
template <typename T>
class SpscRing {
  static_assert(std::is_trivially_copyable_v<T> && std::is_default_constructible_v<T>,
                "SpscRing<T> moves elements by copy: T must be trivially copyable");

 public:
  struct Config {
    /// Elements held at most (≥ 1); rounded up to a power of two, see capacity().
    std::size_t capacity = 4096;
  };

  explicit SpscRing(const Config& config) : slots_(rounded_capacity(config.capacity)), mask_(slots_.size() - 1) {}
  explicit SpscRing(std::size_t capacity) : SpscRing(Config{capacity}) {}

  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  // ---- producer ------------------------------------------------------------------------------

  /// Appends `value` if there is room. Returns false when the ring is full or closed; the value is
  /// then still the caller's (nothing is counted as dropped).
  [[nodiscard]] bool try_push(const T& value) noexcept { return try_push(std::span<const T>(&value, 1)) == 1; }

  /// Appends the leading elements of `values` that fit; returns how many. The rest stay the
  /// caller's (nothing is counted as dropped). Returns 0 once closed.
  [[nodiscard]] std::size_t try_push(std::span<const T> values) noexcept {
    if (closed_.load(std::memory_order_relaxed)) return 0;  // only the producer writes closed_
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    std::uint64_t room = slots_.size() - (tail - head_cache_);
    if (room < values.size()) {
      head_cache_ = head_.load(std::memory_order_acquire);
      room = slots_.size() - (tail - head_cache_);
    }
    const std::size_t n = std::min<std::size_t>(values.size(), room);
    if (n == 0) return 0;
    const std::size_t start = static_cast<std::size_t>(tail) & mask_;
    const std::size_t first_run = std::min(n, slots_.size() - start);
    std::copy_n(values.data(), first_run, slots_.data() + start);
    std::copy_n(values.data() + first_run, n - first_run, slots_.data());
    tail_.store(tail + n, std::memory_order_release);
    return n;
  }

  /// Lossy push for a producer that must not wait: appends `value` if there is room, otherwise
  /// counts it in dropped(). Returns whether it was stored. A push after close() is dropped too.
  bool push(const T& value) noexcept { return push(std::span<const T>(&value, 1)) == 1; }

  /// Lossy bulk push: appends the leading elements that fit and counts the rest in dropped().
  /// Returns how many were stored.
  std::size_t push(std::span<const T> values) noexcept {
    const std::size_t n = try_push(values);
    if (n < values.size()) dropped_.fetch_add(values.size() - n, std::memory_order_relaxed);
    return n;
  }

  /// Marks the end of the stream: the consumer drains what is left, then finished() is true.
  void close() noexcept { closed_.store(true, std::memory_order_release); }

  // ---- consumer ------------------------------------------------------------------------------

  /// Takes the oldest element into `out`. Returns false when the ring is empty.
  [[nodiscard]] bool try_pop(T& out) noexcept { return try_pop(std::span<T>(&out, 1)) == 1; }

  /// Takes up to out.size() oldest elements, in order, into the front of `out`; returns how many.
  [[nodiscard]] std::size_t try_pop(std::span<T> out) noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    std::uint64_t available = tail_cache_ - head;
    if (available < out.size()) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      available = tail_cache_ - head;
    }
    const std::size_t n = std::min<std::size_t>(out.size(), available);
    if (n == 0) return 0;
    const std::size_t start = static_cast<std::size_t>(head) & mask_;
    const std::size_t first_run = std::min(n, slots_.size() - start);
    std::copy_n(slots_.data() + start, first_run, out.data());
    std::copy_n(slots_.data(), n - first_run, out.data() + first_run);
    head_.store(head + n, std::memory_order_release);
    return n;
  }

  /// True once the producer has closed the ring and every element pushed before close() has been
  /// popped. closed_ is read first: its acquire makes the final tail visible, so "closed and
  /// head == tail" cannot miss an element pushed just before close().
  [[nodiscard]] bool finished() const noexcept {
    if (!closed_.load(std::memory_order_acquire)) return false;
    return head_.load(std::memory_order_relaxed) == tail_.load(std::memory_order_acquire);
  }

  // ---- any thread ----------------------------------------------------------------------------

  /// Elements held at most: the configured capacity rounded up to a power of two.
  [[nodiscard]] std::size_t capacity() const noexcept { return slots_.size(); }

  /// Elements currently held (exact only when neither side is running).
  [[nodiscard]] std::size_t size_approx() const noexcept {
    // head first: both only grow and head ≤ tail at every instant, so a later tail is ≥ this head.
    const std::uint64_t head = head_.load(std::memory_order_acquire);
    const std::uint64_t tail = tail_.load(std::memory_order_acquire);
    return static_cast<std::size_t>(tail - head);
  }

  [[nodiscard]] bool closed() const noexcept { return closed_.load(std::memory_order_acquire); }
  /// Elements lost by push() because the ring was full or closed.
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  /// Elements stored since construction.
  [[nodiscard]] std::uint64_t pushed() const noexcept { return tail_.load(std::memory_order_acquire); }
  /// Elements taken since construction.
  [[nodiscard]] std::uint64_t popped() const noexcept { return head_.load(std::memory_order_acquire); }

 private:
  static std::size_t rounded_capacity(std::size_t requested) {
    require(requested >= 1, "capacity", "must be at least 1 (elements)");
    require(requested <= (std::numeric_limits<std::size_t>::max() >> 2) / sizeof(T), "capacity",
            "is too large (elements)");
    return std::bit_ceil(requested);
  }

  // Read-only after construction; shared by both sides.
  std::vector<T> slots_;
  std::size_t mask_;

  // Producer's line: its position, its view of the consumer's, the drop counter and the close flag.
  alignas(kCacheLineBytes) std::atomic<std::uint64_t> tail_{0};
  std::uint64_t head_cache_ = 0;
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<bool> closed_{false};

  // Consumer's line.
  alignas(kCacheLineBytes) std::atomic<std::uint64_t> head_{0};
  std::uint64_t tail_cache_ = 0;
};

}  // namespace evlink::estimator
