// CircularBuffer: FIFO order, both overflow policies, random access, iterators, and a property test
// against std::deque over random operation sequences.
#include "evlink/estimator/circular_buffer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <numeric>
#include <random>
#include <set>
#include <vector>

#include "evlink/core/error.hpp"
#include "evlink/core/event.hpp"

namespace evlink::estimator {
namespace {

TEST(CircularBuffer, RejectsZeroCapacity) {
  try {
    CircularBuffer<int> b(0);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "capacity");
  }
}

TEST(CircularBuffer, FifoOrderAcrossWrapAround) {
  // GIVEN a ring of 4
  CircularBuffer<int> b(4);
  // WHEN more than its capacity passes through it in small steps
  int next_in = 0;
  int next_out = 0;
  for (int round = 0; round < 10; ++round) {
    for (int i = 0; i < 3; ++i) EXPECT_TRUE(b.push_back(next_in++));
    while (b.size() > 1) {
      // THEN elements leave in the order they came
      EXPECT_EQ(b.front(), next_out++);
      b.pop_front();
    }
  }
  EXPECT_EQ(b.overflow_count(), 0u);
  EXPECT_EQ(b.size(), 1u);
  EXPECT_EQ(b.back(), next_in - 1);
}

TEST(CircularBuffer, OverwriteOldestKeepsNewestAndCounts) {
  CircularBuffer<int> b(3, OverflowPolicy::kOverwriteOldest);
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(b.push_back(i));
  ASSERT_EQ(b.size(), 3u);
  EXPECT_TRUE(b.full());
  EXPECT_EQ(b[0], 2);
  EXPECT_EQ(b[1], 3);
  EXPECT_EQ(b[2], 4);
  EXPECT_EQ(b.overflow_count(), 2u);
  b.reset_overflow_count();
  EXPECT_EQ(b.overflow_count(), 0u);
}

TEST(CircularBuffer, RejectNewestKeepsOldestAndCounts) {
  CircularBuffer<int> b(3, OverflowPolicy::kRejectNewest);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(b.push_back(i));
  EXPECT_FALSE(b.push_back(3));
  EXPECT_FALSE(b.push_back(4));
  EXPECT_EQ(b.overflow_count(), 2u);
  EXPECT_EQ(std::vector<int>(b.begin(), b.end()), (std::vector<int>{0, 1, 2}));
}

TEST(CircularBuffer, BulkPushBothPolicies) {
  const std::vector<int> v{1, 2, 3, 4, 5, 6, 7};
  CircularBuffer<int> overwrite(4, OverflowPolicy::kOverwriteOldest);
  overwrite.push_back(0);
  EXPECT_EQ(overwrite.push_back(std::span<const int>(v)), v.size());
  EXPECT_EQ(std::vector<int>(overwrite.begin(), overwrite.end()), (std::vector<int>{4, 5, 6, 7}));
  EXPECT_EQ(overwrite.overflow_count(), 4u);  // the 0 and 1, 2, 3

  CircularBuffer<int> reject(4, OverflowPolicy::kRejectNewest);
  reject.push_back(0);
  EXPECT_EQ(reject.push_back(std::span<const int>(v)), 3u);
  EXPECT_EQ(std::vector<int>(reject.begin(), reject.end()), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(reject.overflow_count(), 4u);
}

TEST(CircularBuffer, CheckedAccessAndPopOnEmptyThrow) {
  CircularBuffer<int> b(2);
  EXPECT_THROW(b.pop_front(), std::out_of_range);
  EXPECT_THROW(static_cast<void>(b.at(0)), std::out_of_range);
  b.push_back(7);
  EXPECT_EQ(b.at(0), 7);
  EXPECT_THROW(static_cast<void>(b.at(1)), std::out_of_range);
  EXPECT_EQ(b.pop_front(5), 1u);
  EXPECT_TRUE(b.empty());
}

TEST(CircularBuffer, IteratorsAreRandomAccessAndWorkWithAlgorithms) {
  CircularBuffer<int> b(8);
  for (int i = 0; i < 11; ++i) b.push_back((i * 5) % 11);  // wraps: the ring starts mid-storage
  std::vector<int> expected(b.begin(), b.end());
  // std::sort needs the full random-access iterator contract.
  std::sort(b.begin(), b.end());
  std::sort(expected.begin(), expected.end());
  EXPECT_TRUE(std::equal(b.cbegin(), b.cend(), expected.begin(), expected.end()));
  EXPECT_EQ(b.end() - b.begin(), 8);
  auto it = b.begin();
  it += 3;
  EXPECT_EQ(*it, expected[3]);
  EXPECT_EQ(it[2], expected[5]);
  EXPECT_EQ(*(2 + it), expected[5]);
  EXPECT_TRUE(b.begin() < it);
  CircularBuffer<int>::const_iterator cit = it;  // iterator → const_iterator
  EXPECT_EQ(cit, it);
  EXPECT_EQ(std::ranges::distance(b), 8);
}

TEST(CircularBuffer, StorageNeverMovesAfterConstruction) {
  // GIVEN a full ring of events, whose slot addresses are recorded
  CircularBuffer<Event> b(64);
  for (int i = 0; i < 64; ++i) b.push_back(make_event(i, 0, 0, 1));
  std::set<const Event*> slots;
  for (const Event& e : b) slots.insert(&e);
  ASSERT_EQ(slots.size(), 64u);
  // WHEN many more elements pass through, with both push forms
  std::vector<Event> batch(100);
  for (int round = 0; round < 100; ++round) {
    b.push_back(make_event(round, 1, 1, 0));
    b.push_back(std::span<const Event>(batch).first(static_cast<std::size_t>(round % 100)));
    b.pop_front(static_cast<std::size_t>(round % 7));
  }
  // THEN every element still lives in one of the original slots, and capacity is unchanged
  EXPECT_EQ(b.capacity(), 64u);
  for (const Event& e : b) EXPECT_TRUE(slots.count(&e) == 1);
}

// Model-based property test: the same random operations on CircularBuffer and on a std::deque
// that implements the policy by hand must give the same contents and the same overflow count.
template <OverflowPolicy kPolicy>
void run_against_deque(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const std::size_t cap = std::uniform_int_distribution<std::size_t>(1, 17)(rng);
  CircularBuffer<int> ring(cap, kPolicy);
  std::deque<int> model;
  std::uint64_t model_overflow = 0;
  int next = 0;
  const auto model_push = [&](int v) {
    if (model.size() == cap) {
      ++model_overflow;
      if (kPolicy == OverflowPolicy::kRejectNewest) return false;
      model.pop_front();
    }
    model.push_back(v);
    return true;
  };
  std::uniform_int_distribution<int> op(0, 9);
  const int steps = std::uniform_int_distribution<int>(1, 200)(rng);
  for (int s = 0; s < steps; ++s) {
    switch (op(rng)) {
      case 0:
      case 1:
      case 2: {
        const int v = next++;
        ASSERT_EQ(ring.push_back(v), model_push(v));
        break;
      }
      case 3:
      case 4: {
        std::vector<int> vs(std::uniform_int_distribution<std::size_t>(0, 2 * cap + 1)(rng));
        for (int& v : vs) v = next++;
        std::size_t stored = 0;
        for (const int v : vs) stored += model_push(v) ? 1 : 0;
        ASSERT_EQ(ring.push_back(std::span<const int>(vs)), stored);
        break;
      }
      case 5:
        if (!model.empty()) {
          ring.pop_front();
          model.pop_front();
        }
        break;
      case 6: {
        const std::size_t n = std::uniform_int_distribution<std::size_t>(0, cap + 2)(rng);
        const std::size_t expect = std::min(n, model.size());
        ASSERT_EQ(ring.pop_front(n), expect);
        model.erase(model.begin(), model.begin() + static_cast<std::ptrdiff_t>(expect));
        break;
      }
      case 7:
        if (std::uniform_int_distribution<int>(0, 9)(rng) == 0) {
          ring.clear();
          model.clear();
        }
        break;
      default:
        if (!model.empty()) {
          const std::size_t i = std::uniform_int_distribution<std::size_t>(0, model.size() - 1)(rng);
          ring[i] += 1000;  // writes through operator[] must land on the same logical element
          model[i] += 1000;
        }
        break;
    }
    ASSERT_EQ(ring.size(), model.size());
    ASSERT_EQ(ring.overflow_count(), model_overflow);
    ASSERT_EQ(ring.full(), model.size() == cap);
    ASSERT_TRUE(std::equal(ring.begin(), ring.end(), model.begin(), model.end())) << "seed " << seed;
    if (!model.empty()) {
      ASSERT_EQ(ring.front(), model.front());
      ASSERT_EQ(ring.back(), model.back());
      for (std::size_t i = 0; i < model.size(); ++i) ASSERT_EQ(ring.at(i), model[i]);
    }
  }
}

TEST(CircularBuffer, MatchesDequeOverRandomSequencesOverwrite) {
  for (std::uint64_t seed = 1; seed <= 1000; ++seed) {
    run_against_deque<OverflowPolicy::kOverwriteOldest>(seed);
    if (HasFatalFailure()) return;
  }
}

TEST(CircularBuffer, MatchesDequeOverRandomSequencesReject) {
  for (std::uint64_t seed = 1; seed <= 1000; ++seed) {
    run_against_deque<OverflowPolicy::kRejectNewest>(seed);
    if (HasFatalFailure()) return;
  }
}

}  // namespace
}  // namespace evlink::estimator
