// Fixed-capacity ring buffer.
//
// The GA-UKF pipeline (paper, Sec. "Proposed approach", the paragraph "Our overall approach is shown
// in Fig. ...") stores the spatially filtered events in a circular buffer read by the tracking node.
// research/algorithms.md §3.1 item 5 lists the other fixed-capacity histories the reconstruction needs
// (per-track (t, p) of gated events, the decoder's edge list, recent measurements). All of them are
// this class: the storage is allocated once in the constructor and never again, so pushing on a hot
// path costs a copy and an index update, and a full buffer either overwrites its oldest element (a
// sliding history) or rejects the new one (a queue that must not lose what it already holds). Either
// way every lost element is counted in overflow_count(); nothing is dropped silently.
//
// Not thread-safe: one thread owns a CircularBuffer. Between threads use SpscRing (spsc_ring.hpp).
#pragma once

#include <algorithm>
#include <compare>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <span>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "evlink/core/error.hpp"

namespace evlink::estimator {

/// What a push into a full CircularBuffer does. Both count the lost element in overflow_count().
enum class OverflowPolicy : std::uint8_t {
  kOverwriteOldest,  ///< the oldest element is dropped to make room (sliding history)
  kRejectNewest,     ///< the buffer is left as it is and the new element is refused
};

/// Fixed-capacity FIFO ring with random access (index 0 = oldest) and iteration oldest → newest.
///
/// T must be default-constructible and copy-assignable: the constructor default-constructs
/// `capacity` slots once, and pushes copy-assign into them. Popped elements are not destroyed
/// until their slot is reused (the ring never calls a destructor on the hot path).
template <typename T>
class CircularBuffer {
  static_assert(std::is_default_constructible_v<T> && std::is_copy_assignable_v<T>,
                "CircularBuffer<T> needs a default-constructible, copy-assignable T");

  template <bool IsConst>
  class Iter;

 public:
  using value_type = T;
  using size_type = std::size_t;
  using difference_type = std::ptrdiff_t;
  using reference = T&;
  using const_reference = const T&;
  using iterator = Iter<false>;
  using const_iterator = Iter<true>;

  struct Config {
    std::size_t capacity = 1024;                               ///< elements held at most (≥ 1)
    OverflowPolicy policy = OverflowPolicy::kOverwriteOldest;  ///< what a push into a full ring does
  };

  /// Allocates all `config.capacity` slots. Throws ConfigError("capacity", ...) when it is 0.
  explicit CircularBuffer(const Config& config) : policy_(config.policy) {
    require(config.capacity >= 1, "capacity", "must be at least 1 (elements)");
    slots_.resize(config.capacity);
  }

  explicit CircularBuffer(std::size_t capacity, OverflowPolicy policy = OverflowPolicy::kOverwriteOldest)
      : CircularBuffer(Config{capacity, policy}) {}

  /// Appends `value` as the newest element. Returns false only when the ring is full and the
  /// policy is kRejectNewest; with kOverwriteOldest a full ring drops its oldest element instead.
  bool push_back(const T& value) {
    if (size_ == capacity()) {
      ++overflow_;
      if (policy_ == OverflowPolicy::kRejectNewest) return false;
      slots_[head_] = value;  // the oldest slot becomes the newest
      head_ = wrap(head_ + 1);
      return true;
    }
    slots_[wrap(head_ + size_)] = value;
    ++size_;
    return true;
  }

  /// Appends `values` in order (values.back() becomes the newest). Returns how many were stored:
  /// with kRejectNewest the leading values that fit; with kOverwriteOldest all of them (when there
  /// are more than capacity(), only the last capacity() remain). Lost elements — refused new ones
  /// or overwritten old ones — are added to overflow_count().
  std::size_t push_back(std::span<const T> values) {
    const std::size_t cap = capacity();
    if (policy_ == OverflowPolicy::kRejectNewest) {
      const std::size_t n = std::min(values.size(), cap - size_);
      write_at_tail(values.first(n));
      overflow_ += values.size() - n;
      return n;
    }
    if (values.size() >= cap) {
      // Everything held now and all but the last `cap` new values are overwritten.
      overflow_ += size_ + (values.size() - cap);
      head_ = 0;
      size_ = 0;
      write_at_tail(values.last(cap));
      return values.size();
    }
    const std::size_t lost = size_ + values.size() > cap ? size_ + values.size() - cap : 0;
    head_ = wrap(head_ + lost);
    size_ -= lost;
    overflow_ += lost;
    write_at_tail(values);
    return values.size();
  }

  /// Removes the oldest element. Throws std::out_of_range when empty.
  void pop_front() {
    if (size_ == 0) throw std::out_of_range("CircularBuffer::pop_front: buffer is empty");
    head_ = wrap(head_ + 1);
    --size_;
  }

  /// Removes up to `n` oldest elements; returns how many were removed.
  std::size_t pop_front(std::size_t n) noexcept {
    n = std::min(n, size_);
    head_ = wrap(head_ + n);
    size_ -= n;
    return n;
  }

  /// Removes all elements (keeps the storage and the overflow count).
  void clear() noexcept {
    head_ = 0;
    size_ = 0;
  }

  /// Element `i` counted from the oldest (0) to the newest (size() - 1). Unchecked.
  [[nodiscard]] T& operator[](std::size_t i) noexcept { return slots_[wrap(head_ + i)]; }
  [[nodiscard]] const T& operator[](std::size_t i) const noexcept { return slots_[wrap(head_ + i)]; }

  /// Checked element access: throws std::out_of_range when i >= size().
  [[nodiscard]] T& at(std::size_t i) {
    check_index(i);
    return (*this)[i];
  }
  [[nodiscard]] const T& at(std::size_t i) const {
    check_index(i);
    return (*this)[i];
  }

  /// Oldest and newest elements. Precondition: !empty() (unchecked, like std::deque).
  [[nodiscard]] T& front() noexcept { return (*this)[0]; }
  [[nodiscard]] const T& front() const noexcept { return (*this)[0]; }
  [[nodiscard]] T& back() noexcept { return (*this)[size_ - 1]; }
  [[nodiscard]] const T& back() const noexcept { return (*this)[size_ - 1]; }

  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] std::size_t capacity() const noexcept { return slots_.size(); }
  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
  [[nodiscard]] bool full() const noexcept { return size_ == slots_.size(); }
  [[nodiscard]] OverflowPolicy policy() const noexcept { return policy_; }

  /// Elements lost since construction (or the last reset_overflow_count()): overwritten oldest
  /// ones with kOverwriteOldest, refused new ones with kRejectNewest.
  [[nodiscard]] std::uint64_t overflow_count() const noexcept { return overflow_; }
  void reset_overflow_count() noexcept { overflow_ = 0; }

  [[nodiscard]] iterator begin() noexcept { return iterator(this, 0); }
  [[nodiscard]] iterator end() noexcept { return iterator(this, static_cast<difference_type>(size_)); }
  [[nodiscard]] const_iterator begin() const noexcept { return const_iterator(this, 0); }
  [[nodiscard]] const_iterator end() const noexcept {
    return const_iterator(this, static_cast<difference_type>(size_));
  }
  [[nodiscard]] const_iterator cbegin() const noexcept { return begin(); }
  [[nodiscard]] const_iterator cend() const noexcept { return end(); }

 private:
  /// Random-access iterator over logical positions (0 = oldest); stays valid across pushes that
  /// do not overflow, and always refers to "the i-th oldest element".
  template <bool IsConst>
  class Iter {
    using Owner = std::conditional_t<IsConst, const CircularBuffer, CircularBuffer>;

   public:
    using iterator_category = std::random_access_iterator_tag;
    using iterator_concept = std::random_access_iterator_tag;
    using value_type = T;
    using difference_type = std::ptrdiff_t;
    using pointer = std::conditional_t<IsConst, const T*, T*>;
    using reference = std::conditional_t<IsConst, const T&, T&>;

    Iter() = default;
    Iter(Owner* owner, difference_type index) noexcept : owner_(owner), index_(index) {}
    /// iterator → const_iterator (implicit, as in the standard containers). A template, so that
    /// it never counts as the copy constructor of the mutable iterator.
    template <bool OtherConst>
      requires(IsConst && !OtherConst)
    Iter(const Iter<OtherConst>& other) noexcept : owner_(other.owner_), index_(other.index_) {}

    reference operator*() const noexcept { return (*owner_)[static_cast<std::size_t>(index_)]; }
    pointer operator->() const noexcept { return &**this; }
    reference operator[](difference_type n) const noexcept { return (*owner_)[static_cast<std::size_t>(index_ + n)]; }

    Iter& operator++() noexcept {
      ++index_;
      return *this;
    }
    Iter operator++(int) noexcept {
      Iter old = *this;
      ++index_;
      return old;
    }
    Iter& operator--() noexcept {
      --index_;
      return *this;
    }
    Iter operator--(int) noexcept {
      Iter old = *this;
      --index_;
      return old;
    }
    Iter& operator+=(difference_type n) noexcept {
      index_ += n;
      return *this;
    }
    Iter& operator-=(difference_type n) noexcept {
      index_ -= n;
      return *this;
    }
    friend Iter operator+(Iter it, difference_type n) noexcept { return it += n; }
    friend Iter operator+(difference_type n, Iter it) noexcept { return it += n; }
    friend Iter operator-(Iter it, difference_type n) noexcept { return it -= n; }
    friend difference_type operator-(const Iter& a, const Iter& b) noexcept { return a.index_ - b.index_; }
    friend bool operator==(const Iter& a, const Iter& b) noexcept { return a.index_ == b.index_; }
    friend std::strong_ordering operator<=>(const Iter& a, const Iter& b) noexcept { return a.index_ <=> b.index_; }

   private:
    template <bool>
    friend class Iter;
    Owner* owner_ = nullptr;
    difference_type index_ = 0;
  };

  /// Physical slot of logical position `i` (i < 2·capacity): a compare instead of a division.
  [[nodiscard]] std::size_t wrap(std::size_t i) const noexcept { return i >= slots_.size() ? i - slots_.size() : i; }

  void check_index(std::size_t i) const {
    if (i >= size_) throw std::out_of_range("CircularBuffer::at: index past the newest element");
  }

  /// Copies values (at most capacity() - size()) after the newest element, in two runs at most.
  void write_at_tail(std::span<const T> values) {
    const std::size_t tail = wrap(head_ + size_);
    const std::size_t first_run = std::min(values.size(), slots_.size() - tail);
    std::copy_n(values.begin(), first_run, slots_.begin() + static_cast<difference_type>(tail));
    std::copy(values.begin() + static_cast<difference_type>(first_run), values.end(), slots_.begin());
    size_ += values.size();
  }

  std::vector<T> slots_;
  std::size_t head_ = 0;  ///< slot of the oldest element
  std::size_t size_ = 0;
  std::uint64_t overflow_ = 0;
  OverflowPolicy policy_;
};

static_assert(std::random_access_iterator<CircularBuffer<int>::iterator>);
static_assert(std::random_access_iterator<CircularBuffer<int>::const_iterator>);

}  // namespace evlink::estimator
