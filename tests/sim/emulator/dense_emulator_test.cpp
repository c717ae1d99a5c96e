// The dense (frame-stepping) reference against the sparse emulator on shared scenes: per-pixel
// event counts and event times must agree to within one dense step.
#include "evlink/sim/emulator/dense_emulator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "emulator_testing.hpp"
#include "evlink/core/error.hpp"
#include "evlink/sim/emulator/sparse_emulator.hpp"

namespace evlink::sim::emulator {
namespace {

struct Agreement {
  std::size_t sparse_events = 0;
  std::size_t dense_events = 0;
  std::size_t pixels = 0;          // pixels with events in either mode
  std::size_t equal_count = 0;     // pixels whose counts are equal
  std::size_t off_by_more_than_one = 0;
  std::size_t matched = 0;         // sparse events with a dense partner (same polarity, |Δt| ≤ tol)
};

// Pairs each pixel's events in order (greedy, same polarity, within tol µs).
Agreement compare(const std::vector<Event>& sparse, const std::vector<Event>& dense, int width, TimeUs tol) {
  Agreement a;
  a.sparse_events = sparse.size();
  a.dense_events = dense.size();
  auto ps = testing::by_pixel(sparse, width);
  auto pd = testing::by_pixel(dense, width);
  for (const auto& [index, d] : pd) ps[index];  // union of keys
  for (const auto& [index, s] : ps) {
    const std::vector<Event>& d = pd[index];
    ++a.pixels;
    a.equal_count += s.size() == d.size();
    a.off_by_more_than_one += (s.size() > d.size() + 1 || d.size() > s.size() + 1);
    std::size_t j = 0;
    for (const Event& e : s) {
      while (j < d.size() && d[j].t < e.t - tol) ++j;
      if (j < d.size() && std::abs(d[j].t - e.t) <= tol && d[j].p == e.p) {
        ++a.matched;
        ++j;
      }
    }
  }
  return a;
}

void expect_agreement(const Agreement& a, double min_equal_pixels, double min_matched) {
  const std::string summary = "sparse " + std::to_string(a.sparse_events) + " dense " + std::to_string(a.dense_events) +
                              " pixels " + std::to_string(a.pixels) + " equal " + std::to_string(a.equal_count) +
                              " off>1 " + std::to_string(a.off_by_more_than_one) + " matched " + std::to_string(a.matched);
  SCOPED_TRACE(summary);
  ::testing::Test::RecordProperty("agreement", summary);
  ASSERT_GT(a.sparse_events, 500U);
  const double total_ratio = static_cast<double>(a.dense_events) / static_cast<double>(a.sparse_events);
  EXPECT_NEAR(total_ratio, 1.0, 0.01);
  EXPECT_GE(static_cast<double>(a.equal_count), min_equal_pixels * static_cast<double>(a.pixels));
  EXPECT_LE(static_cast<double>(a.off_by_more_than_one), 0.05 * static_cast<double>(a.pixels));
  EXPECT_GE(static_cast<double>(a.matched), min_matched * static_cast<double>(a.sparse_events));
}

EmulatorConfig comparison_config() {
  EmulatorConfig c = testing::quiet_evk4();
  c.pixel.jitter_us = 0.0;  // jitter draws are keyed by event ordinal: keep the modes comparable
  return c;
}

TEST(DenseEmulator, AgreesWithSparseOnAStaticBlinkingLed) {
  // GIVEN a static Gaussian LED blinking a bit pattern at 10 kbit/s
  SyntheticSource src(Geometry{24, 24}, 200.0);
  SyntheticTransmitter tx = testing::gaussian_led(11.4, 12.2, 4000.0, 2.2);
  tx.bits = {1, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 1};
  tx.bit_period_us = 100.0;
  src.add(tx);
  const EmulatorConfig cfg = comparison_config();
  // WHEN run sparse and dense (0.5 µs frames) over the same pixels
  SparseEmulator sparse(cfg, src);
  DenseEmulator dense(cfg, src, Region{0, 0, 24, 24}, 0.5);
  const auto s = testing::run(sparse, 10'000);
  const auto d = testing::run(dense, 10'000);
  // THEN counts and times agree to within one dense step (+1 µs of stamp rounding); the rare
  // misses are near-grazing crossings, after which a pixel's two histories differ by a phase.
  const Agreement a = compare(s.events, d.events, 24, 2);
  expect_agreement(a, 0.9, 0.95);
  EXPECT_LT(sparse.stats().steps * 20, dense.stats().steps);
}

TEST(DenseEmulator, AgreesWithSparseOnAFastMovingTenKilohertzLed) {
  // GIVEN a 10 kHz square-wave LED moving at 10,000 px/s
  SyntheticSource src(Geometry{72, 20}, 200.0);
  SyntheticTransmitter tx = testing::gaussian_led(8.0, 10.3, 4000.0, 2.0);
  tx.motion = SyntheticTransmitter::Motion::kLinear;
  tx.vx_px_per_s = 10'000.0;
  tx.bits = {1, 0};
  tx.bit_period_us = 50.0;
  src.add(tx);
  EmulatorConfig cfg = comparison_config();
  cfg.max_motion_px = 0.1;
  SparseEmulator sparse(cfg, src);
  DenseEmulator dense(cfg, src, Region{0, 0, 72, 20}, 0.5);
  const auto s = testing::run(sparse, 6'000);
  const auto d = testing::run(dense, 6'000);
  const Agreement a = compare(s.events, d.events, 72, 2);
  expect_agreement(a, 0.85, 0.9);
}

TEST(DenseEmulator, ValidatesItsArguments) {
  const SyntheticSource src(Geometry{16, 16}, 10.0);
  EXPECT_THROW(DenseEmulator(EmulatorConfig::evk4(), src, Region{10, 0, 10, 4}, 1.0), ConfigError);
  EXPECT_THROW(DenseEmulator(EmulatorConfig::evk4(), src, Region{0, 0, 4, 4}, 0.7), ConfigError);
  EXPECT_NO_THROW(DenseEmulator(EmulatorConfig::evk4(), src, Region{0, 0, 4, 4}, 2.5));
}

TEST(DenseEmulator, NoiseRateMatchesTheConfiguredOne) {
  SyntheticSource src(Geometry{32, 32}, 2.0);
  EmulatorConfig cfg = EmulatorConfig::noisy();
  cfg.pixel.refractory_us = 0.0;
  cfg.pixel.latency_us = 0.0;
  cfg.pixel.jitter_us = 0.0;
  DenseEmulator dense(cfg, src, Region{0, 0, 32, 32}, 100.0);
  const auto d = testing::run(dense, 500'000);
  double expect = 0.0;
  for (std::uint32_t i = 0; i < 32U * 32U; ++i) expect += 0.5 * dense.noise().rate_hz(i);
  EXPECT_NEAR(static_cast<double>(d.events.size()), expect, 3.0 * std::sqrt(expect) + 0.01 * expect);
}

}  // namespace
}  // namespace evlink::sim::emulator
