// SpscRing: single-thread semantics (capacity rounding, full/empty, lossy vs non-lossy push, close),
// a model test against std::deque, and two-thread stress tests (order, completeness, drop accounting)
// that are also run under ThreadSanitizer.
#include "evlink/estimator/spsc_ring.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <deque>
#include <random>
#include <thread>
#include <vector>

#include "evlink/core/error.hpp"
#include "evlink/core/event.hpp"

namespace evlink::estimator {
namespace {

TEST(SpscRing, CapacityIsRoundedUpToPowerOfTwo) {
  EXPECT_EQ(SpscRing<int>(1).capacity(), 1u);
  EXPECT_EQ(SpscRing<int>(5).capacity(), 8u);
  EXPECT_EQ(SpscRing<int>(4096).capacity(), 4096u);
  try {
    SpscRing<int> r(0);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "capacity");
  }
}

TEST(SpscRing, IndicesLiveOnSeparateCacheLines) {
  static_assert(alignof(SpscRing<Event>) >= kCacheLineBytes);
  static_assert(sizeof(SpscRing<Event>) >= 3 * kCacheLineBytes);
  SUCCEED();
}

TEST(SpscRing, TryPushFailsWhenFullWithoutCountingADrop) {
  SpscRing<int> r(4);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(r.try_push(i));
  EXPECT_FALSE(r.try_push(99));
  EXPECT_EQ(r.dropped(), 0u);  // the caller still holds 99
  int v = -1;
  ASSERT_TRUE(r.try_pop(v));
  EXPECT_EQ(v, 0);
  EXPECT_TRUE(r.try_push(4));
  for (int expect = 1; expect <= 4; ++expect) {
    ASSERT_TRUE(r.try_pop(v));
    EXPECT_EQ(v, expect);
  }
  EXPECT_FALSE(r.try_pop(v));
}

TEST(SpscRing, LossyPushCountsEveryDrop) {
  SpscRing<int> r(4);
  const std::vector<int> v{0, 1, 2, 3, 4, 5};
  EXPECT_EQ(r.push(std::span<const int>(v)), 4u);
  EXPECT_EQ(r.dropped(), 2u);
  EXPECT_FALSE(r.push(6));
  EXPECT_EQ(r.dropped(), 3u);
  EXPECT_EQ(r.pushed(), 4u);
  std::vector<int> out(10, -1);
  EXPECT_EQ(r.try_pop(std::span<int>(out)), 4u);
  EXPECT_EQ(std::vector<int>(out.begin(), out.begin() + 4), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(r.popped(), 4u);
}

TEST(SpscRing, CloseLetsTheConsumerDrainThenFinish) {
  SpscRing<int> r(8);
  EXPECT_TRUE(r.try_push(1));
  EXPECT_TRUE(r.try_push(2));
  EXPECT_FALSE(r.finished());
  r.close();
  EXPECT_TRUE(r.closed());
  EXPECT_FALSE(r.finished());   // two elements left to drain
  EXPECT_FALSE(r.try_push(3));  // nothing enters after close
  EXPECT_FALSE(r.push(3));
  EXPECT_EQ(r.dropped(), 1u);  // ... and the lossy push counts it
  int v = 0;
  ASSERT_TRUE(r.try_pop(v));
  ASSERT_TRUE(r.try_pop(v));
  EXPECT_EQ(v, 2);
  EXPECT_TRUE(r.finished());
}

TEST(SpscRing, MatchesDequeInOneThread) {
  // Random bulk pushes and pops across many wrap-arounds, checked element by element.
  std::mt19937_64 rng(7);
  SpscRing<std::uint32_t> r(16);
  std::deque<std::uint32_t> model;
  std::uint32_t next = 0;
  std::vector<std::uint32_t> buf(40);
  for (int step = 0; step < 20'000; ++step) {
    const std::size_t n = std::uniform_int_distribution<std::size_t>(0, 20)(rng);
    if (rng() % 2 == 0) {
      for (std::size_t i = 0; i < n; ++i) buf[i] = next + static_cast<std::uint32_t>(i);
      const std::size_t stored = r.try_push(std::span<const std::uint32_t>(buf.data(), n));
      ASSERT_EQ(stored, std::min(n, r.capacity() - model.size()));
      for (std::size_t i = 0; i < stored; ++i) model.push_back(next++);
    } else {
      const std::size_t got = r.try_pop(std::span<std::uint32_t>(buf.data(), n));
      ASSERT_EQ(got, std::min(n, model.size()));
      for (std::size_t i = 0; i < got; ++i) {
        ASSERT_EQ(buf[i], model.front());
        model.pop_front();
      }
    }
    ASSERT_EQ(r.size_approx(), model.size());
  }
}

// Sanitizer builds run several times slower; the stress still moves millions of elements.
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
constexpr std::uint64_t kStressItems = 2'000'000;
#else
constexpr std::uint64_t kStressItems = 8'000'000;
#endif

TEST(SpscRing, TwoThreadsDeliverEverythingInOrder) {
  // GIVEN a small ring (many wrap-arounds, many full/empty transitions)
  SpscRing<std::uint64_t> ring(1024);
  // WHEN a producer pushes 0..N-1 with a mix of single and bulk non-lossy pushes, retrying when full,
  std::thread producer([&] {
    std::mt19937_64 rng(11);
    std::vector<std::uint64_t> batch(300);
    std::uint64_t next = 0;
    while (next < kStressItems) {
      if (rng() % 4 == 0) {
        if (ring.try_push(next)) {
          ++next;
        } else {
          std::this_thread::yield();
        }
        continue;
      }
      const std::size_t n = std::min<std::uint64_t>(1 + rng() % batch.size(), kStressItems - next);
      for (std::size_t i = 0; i < n; ++i) batch[i] = next + i;
      std::size_t done = 0;
      while (done < n) {
        const std::size_t k = ring.try_push(std::span<const std::uint64_t>(batch.data() + done, n - done));
        if (k == 0) std::this_thread::yield();
        done += k;
      }
      next += n;
    }
    ring.close();
  });
  // ... and a consumer pops with mixed sizes until finished()
  std::uint64_t expected = 0;
  bool in_order = true;
  std::vector<std::uint64_t> out(500);
  std::mt19937_64 rng(12);
  while (!ring.finished()) {
    const std::size_t want = 1 + rng() % out.size();
    const std::size_t got = ring.try_pop(std::span<std::uint64_t>(out.data(), want));
    if (got == 0) {
      std::this_thread::yield();
      continue;
    }
    for (std::size_t i = 0; i < got; ++i) {
      in_order = in_order && out[i] == expected;
      ++expected;
    }
  }
  producer.join();
  // THEN every element arrived exactly once and in order, and nothing was dropped
  EXPECT_TRUE(in_order);
  EXPECT_EQ(expected, kStressItems);
  EXPECT_EQ(ring.dropped(), 0u);
  EXPECT_EQ(ring.pushed(), kStressItems);
  EXPECT_EQ(ring.popped(), kStressItems);
}

TEST(SpscRing, TwoThreadsLossyProducerAccountsForEveryElement) {
  // GIVEN a producer that never waits (the tracker's real-time contract) and a slower consumer
  SpscRing<Event> ring(256);
  constexpr std::uint64_t kItems = kStressItems / 4;
  std::thread producer([&] {
    std::vector<Event> packet(64);
    for (std::uint64_t t = 0; t < kItems;) {
      const std::size_t n = std::min<std::uint64_t>(packet.size(), kItems - t);
      for (std::size_t i = 0; i < n; ++i) packet[i] = make_event(static_cast<TimeUs>(t + i), 1, 2, 1);
      ring.push(std::span<const Event>(packet.data(), n));
      t += n;
    }
    ring.close();
  });
  std::uint64_t received = 0;
  TimeUs last = -1;
  bool increasing = true;
  std::vector<Event> out(100);
  std::mt19937_64 rng(3);
  while (!ring.finished()) {
    const std::size_t got = ring.try_pop(std::span<Event>(out.data(), 1 + rng() % out.size()));
    if (got == 0) {
      std::this_thread::yield();
      continue;
    }
    for (std::size_t i = 0; i < got; ++i) {
      increasing = increasing && out[i].t > last;  // drops leave gaps but never reorder
      last = out[i].t;
    }
    received += got;
  }
  producer.join();
  // THEN received + dropped is exactly what was offered
  EXPECT_TRUE(increasing);
  EXPECT_EQ(received + ring.dropped(), kItems);
  EXPECT_EQ(ring.pushed(), received);
}

}  // namespace
}  // namespace evlink::estimator
