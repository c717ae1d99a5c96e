// KeyframeEmulator (moving background): on a static scene it agrees with the exact sparse
// emulator; a brightening background fires at the analytic crossing times; events × θ follow the
// photoreceptor (ESIM's check) under a moving grating; noise rates, determinism and chunking; and
// make_emulator picks the right emulator (the sparse one refuses a moving background).
#include "evlink/sim/emulator/keyframe_emulator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <numbers>
#include <vector>

#include "emulator_testing.hpp"
#include "evlink/core/error.hpp"
#include "evlink/sim/emulator/sparse_emulator.hpp"

namespace evlink::sim::emulator {
namespace {

using testing::Collected;
using testing::collector;

constexpr Geometry kGeom{48, 32};

/// A SyntheticSource's transmitters over a background B(x, y, t) given as a function.
class MovingBackground final : public IrradianceSource {
 public:
  MovingBackground(const SyntheticSource& tx, std::function<double(int, int, double)> b, double speed_px_s)
      : tx_(tx), b_(std::move(b)), speed_(speed_px_s) {}
  [[nodiscard]] Geometry geometry() const override { return tx_.geometry(); }
  void background(std::span<float> out) const override { background_at(0.0, out); }
  [[nodiscard]] std::size_t transmitter_count() const override { return tx_.transmitter_count(); }
  [[nodiscard]] TransmitterSample transmitter(std::size_t i, double t_us, Side side) const override {
    return tx_.transmitter(i, t_us, side);
  }
  void breakpoints(double t0_us, double t1_us, std::vector<double>& out) const override {
    tx_.breakpoints(t0_us, t1_us, out);
  }
  [[nodiscard]] bool background_dynamic() const override { return true; }
  void background_at(double t_us, std::span<float> out) const override {
    const Geometry g = geometry();
    for (int y = 0; y < g.height; ++y) {
      for (int x = 0; x < g.width; ++x) out[static_cast<std::size_t>(y) * g.width + x] = static_cast<float>(b_(x, y, t_us));
    }
  }
  [[nodiscard]] double background_speed_px_s() const override { return speed_; }

 private:
  const SyntheticSource& tx_;
  std::function<double(int, int, double)> b_;
  double speed_;
};

SyntheticSource blinking_led_scene() {
  SyntheticSource src(kGeom, 100.0);
  SyntheticTransmitter t = testing::gaussian_led(24.0, 16.0, 3000.0, 1.5);
  t.motion = SyntheticTransmitter::Motion::kCircle;
  t.radius_px = 8.0;
  t.speed_px_per_s = 2000.0;
  t.bits = {1, 0, 1, 1, 0, 0};
  t.bit_period_us = 200.0;
  t.rise_us = 2.0;
  src.add(t);
  return src;
}

TEST(KeyframeEmulator, OnAStaticSceneItAgreesWithTheSparseEmulator) {
  const SyntheticSource src = blinking_led_scene();
  const EmulatorConfig cfg = testing::quiet_evk4();
  SparseEmulator sparse(cfg, src);
  KeyframeEmulator keyed(cfg, src);
  const Collected a = testing::run(sparse, 20'000);
  const Collected b = testing::run(keyed, 20'000);
  ASSERT_GT(a.events.size(), 1000U);
  // Both solve the same pixel equations exactly on pieces where the light is linear; they differ
  // only in where the transmitter is sampled (max_motion_px apart in both).
  const auto pa = testing::by_pixel(a.events, kGeom.width);
  const auto pb = testing::by_pixel(b.events, kGeom.width);
  long diff = 0;
  for (int i = 0; i < kGeom.width * kGeom.height; ++i) {
    const auto ia = pa.find(static_cast<std::uint32_t>(i));
    const auto ib = pb.find(static_cast<std::uint32_t>(i));
    const long na = ia == pa.end() ? 0 : static_cast<long>(ia->second.size());
    const long nb = ib == pb.end() ? 0 : static_cast<long>(ib->second.size());
    diff += std::labs(na - nb);
  }
  EXPECT_LE(static_cast<double>(diff), 0.03 * static_cast<double>(a.events.size()))
      << a.events.size() << " vs " << b.events.size();
  EXPECT_EQ(keyed.keyframes_per_window(), 1);  // a static source needs no key frames inside a window
}

TEST(KeyframeEmulator, ABrighteningBackgroundFiresAtTheExactCrossingTimes) {
  // B(t) = B0 + c·t on every pixel, a clean pixel (V = u = ln(B + I_dark), θ = 0.2, no latency):
  // the k-th ON event of every pixel is at t_k = ((B0 + d)·e^{kθ} − d − B0) / c.
  const SyntheticSource tx(kGeom, 0.0);
  constexpr double kB0 = 50.0;
  constexpr double kSlope = 0.02;  // lux/µs: ×1.4 in 1 ms
  const MovingBackground src(tx, [](int, int, double t) { return kB0 + kSlope * t; }, 3000.0);
  const EmulatorConfig cfg = EmulatorConfig::clean();
  KeyframeEmulator emu(cfg, src);
  EXPECT_GT(emu.keyframes_per_window(), 1);
  const Collected c = testing::run(emu, 5000);
  const double d = cfg.pixel.dark_lux;
  const double theta = cfg.pixel.threshold_on;
  const auto per_pixel = testing::by_pixel(c.events, kGeom.width);
  ASSERT_EQ(per_pixel.size(), static_cast<std::size_t>(kGeom.width * kGeom.height));
  const double end_lux = kB0 + kSlope * 5000.0;
  const auto expected = static_cast<std::size_t>(std::floor(std::log((end_lux + d) / (kB0 + d)) / theta));
  for (const auto& [index, events] : per_pixel) {
    ASSERT_EQ(events.size(), expected) << "pixel " << index;
    for (std::size_t k = 0; k < events.size(); ++k) {
      const double tk = ((kB0 + d) * std::exp(static_cast<double>(k + 1) * theta) - d - kB0) / kSlope;
      EXPECT_EQ(events[k].p, 1);
      EXPECT_NEAR(static_cast<double>(events[k].t), std::floor(tk), 1.0) << "pixel " << index << " event " << k;
    }
  }
}

TEST(KeyframeEmulator, EventsTimesThresholdFollowThePhotoreceptorUnderAMovingGrating) {
  // ESIM's check: Σ (ON θ_on − OFF θ_off) of a pixel stays within one threshold of its V(T) − V(0).
  const SyntheticSource tx(kGeom, 0.0);
  constexpr double kSpeed = 400.0;  // px/s
  const MovingBackground src(
      tx,
      [](int x, int, double t) {
        return 200.0 * (1.0 + 0.8 * std::sin(2.0 * std::numbers::pi * (x - kSpeed * t * 1e-6) / 12.0));
      },
      kSpeed);
  const EmulatorConfig cfg = testing::ideal_lowpass_config();
  KeyframeEmulator emu(cfg, src);
  std::vector<double> v0(static_cast<std::size_t>(kGeom.width * kGeom.height));
  for (int y = 0; y < kGeom.height; ++y) {
    for (int x = 0; x < kGeom.width; ++x) {
      v0[static_cast<std::size_t>(y * kGeom.width + x)] =
          emu.pixel(static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y)).v;
    }
  }
  const Collected c = testing::run(emu, 30'000);
  ASSERT_GT(c.events.size(), 5000U);
  std::vector<double> sum(v0.size(), 0.0);
  for (const Event& e : c.events) {
    const auto i = static_cast<std::uint32_t>(e.y * kGeom.width + e.x);
    sum[i] += e.p != 0 ? emu.model().threshold_on(i) : -emu.model().threshold_off(i);
  }
  for (int y = 0; y < kGeom.height; ++y) {
    for (int x = 0; x < kGeom.width; ++x) {
      const auto i = static_cast<std::uint32_t>(y * kGeom.width + x);
      const double dv = emu.pixel(static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y)).v - v0[i];
      const double bound = std::max(emu.model().threshold_on(i), emu.model().threshold_off(i)) + 1e-9;
      ASSERT_LE(std::abs(sum[i] - dv), bound) << "pixel " << x << "," << y;
    }
  }
}

TEST(KeyframeEmulator, NoiseRateMatchesTheConfiguredRate) {
  const SyntheticSource tx(kGeom, 0.0);
  const MovingBackground src(tx, [](int, int, double) { return 300.0; }, 100.0);
  EmulatorConfig cfg = EmulatorConfig::clean();
  cfg.pixel.leak_rate_hz = 20.0;
  cfg.pixel.leak_spread_decades = 0.0;
  KeyframeEmulator emu(cfg, src);
  const Collected c = testing::run(emu, 500'000);
  const double expected = 20.0 * kGeom.width * kGeom.height * 0.5;
  EXPECT_NEAR(static_cast<double>(c.events.size()), expected, 3.0 * std::sqrt(expected));
  for (const EventKind k : c.kinds) EXPECT_EQ(k, EventKind::kLeak);
}

TEST(KeyframeEmulator, SameSeedSameEventsWhateverTheChunking) {
  const SyntheticSource tx = blinking_led_scene();
  const MovingBackground src(
      tx, [](int x, int y, double t) { return 80.0 + 40.0 * std::sin(0.3 * x + 0.2 * y - 0.002 * t); }, 500.0);
  const EmulatorConfig cfg = EmulatorConfig::evk4();
  KeyframeEmulator one(cfg, src);
  KeyframeEmulator chunked(cfg, src);
  const Collected a = testing::run(one, 8000);
  Collected b;
  for (TimeUs t = 1000; t <= 8000; t += 1000) chunked.generate(t, collector(b));
  ASSERT_EQ(a.events.size(), b.events.size());
  ASSERT_GT(a.events.size(), 100U);
  for (std::size_t i = 0; i < a.events.size(); ++i) {
    ASSERT_EQ(a.events[i].t, b.events[i].t);
    ASSERT_EQ(a.events[i].x, b.events[i].x);
    ASSERT_EQ(a.events[i].y, b.events[i].y);
    ASSERT_EQ(a.events[i].p, b.events[i].p);
  }
  for (std::size_t i = 1; i < a.events.size(); ++i) ASSERT_LE(a.events[i - 1].t, a.events[i].t);
  EXPECT_THROW(one.generate(8500, collector(b)), ConfigError);  // not a multiple of window_us
}

TEST(KeyframeEmulator, MakeEmulatorPicksByBackgroundAndTheSparseOneRefusesAMovingBackground) {
  const SyntheticSource tx = blinking_led_scene();
  const MovingBackground moving(tx, [](int, int, double) { return 100.0; }, 10.0);
  const EmulatorConfig cfg = testing::quiet_evk4();
  EXPECT_NE(dynamic_cast<KeyframeEmulator*>(make_emulator(cfg, moving).get()), nullptr);
  EXPECT_NE(dynamic_cast<SparseEmulator*>(make_emulator(cfg, tx).get()), nullptr);
  try {
    const SparseEmulator refused(cfg, moving);
    ADD_FAILURE() << "a moving background was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("KeyframeEmulator"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace evlink::sim::emulator
