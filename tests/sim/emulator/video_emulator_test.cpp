// Video input: constant frames give nothing (clean) or noise only; a brightness step of contrast C
// gives ≈ C/θ events per pixel of the right polarity; output sorted and deterministic.
#include "evlink/sim/emulator/video_emulator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <vector>

#include "evlink/core/error.hpp"

namespace evlink::sim::emulator {
namespace {

constexpr Geometry kGeom{24, 16};

std::vector<float> uniform(float lux) { return std::vector<float>(kGeom.width * kGeom.height, lux); }

struct Collected {
  std::vector<Event> events;
  TimeUs last_window_end = 0;
  bool sorted = true;
  bool windows_in_order = true;
};

EventSink collector(Collected& c) {
  return [&c](const OutputWindow& w) {
    if (w.t_begin != c.last_window_end) c.windows_in_order = false;
    c.last_window_end = w.t_end;
    for (const Event& e : w.events) {
      if (!c.events.empty() && e.t < c.events.back().t) c.sorted = false;
      if (e.t < w.t_begin || e.t >= w.t_end) c.sorted = false;
      c.events.push_back(e);
    }
  };
}

TEST(VideoEmulator, ConstantFramesOfACleanSensorGiveNoEvents) {
  Collected c;
  VideoEmulator emu(EmulatorConfig::clean(), kGeom, uniform(200.0F));
  for (int k = 1; k <= 20; ++k) emu.add_frame(uniform(200.0F), 1000.0 * k, collector(c));
  emu.finish(collector(c));
  EXPECT_TRUE(c.events.empty());
  EXPECT_EQ(emu.frames(), 20u);
}

TEST(VideoEmulator, ABrightnessStepGivesContrastOverThresholdEventsPerPixel) {
  const EmulatorConfig cfg = EmulatorConfig::clean();
  for (const double contrast : {0.5, 1.0, 1.7}) {
    Collected c;
    const float lo = 100.0F;
    const auto hi = static_cast<float>((lo + cfg.pixel.dark_lux) * std::exp(contrast) - cfg.pixel.dark_lux);
    VideoEmulator emu(cfg, kGeom, uniform(lo));
    emu.add_frame(uniform(lo), 1000.0, collector(c));
    emu.add_frame(uniform(hi), 2000.0, collector(c));   // up by `contrast` in log units
    emu.add_frame(uniform(hi), 3000.0, collector(c));
    emu.add_frame(uniform(lo), 4000.0, collector(c));   // and back down
    emu.add_frame(uniform(lo), 5000.0, collector(c));
    emu.finish(collector(c));
    ASSERT_TRUE(c.sorted);
    ASSERT_TRUE(c.windows_in_order);
    std::map<std::pair<int, int>, std::pair<int, int>> per_pixel;  // (on, off)
    for (const Event& e : c.events) {
      auto& n = per_pixel[{e.x, e.y}];
      if (e.p) {
        ++n.first;
        EXPECT_GE(e.t, 1000);
        EXPECT_LT(e.t, 2000 + 100);
      } else {
        ++n.second;
        EXPECT_GE(e.t, 3000);
      }
    }
    ASSERT_EQ(per_pixel.size(), static_cast<std::size_t>(kGeom.width * kGeom.height));
    const int want_on = static_cast<int>(std::floor(contrast / cfg.pixel.threshold_on + 1e-9));
    const int want_off = static_cast<int>(std::floor(contrast / cfg.pixel.threshold_off + 1e-9));
    for (const auto& [xy, n] : per_pixel) {
      EXPECT_EQ(n.first, want_on) << "contrast " << contrast;
      // The OFF side starts from a reference left up to one θ_on below the top.
      EXPECT_GE(n.second, want_off - 1) << "contrast " << contrast;
      EXPECT_LE(n.second, want_off + 1) << "contrast " << contrast;
    }
  }
}

TEST(VideoEmulator, ALinearRampIsTimedInsideTheFrameInterval) {
  // One frame interval of 10 ms from I to I·e^1: u rises linearly in time (in log units, only
  // approximately — the irradiance is linear), so the 5 ON crossings spread over the interval
  // instead of sitting at the frame instants.
  const EmulatorConfig cfg = EmulatorConfig::clean();
  Collected c;
  VideoEmulator emu(cfg, kGeom, uniform(100.0F));
  emu.add_frame(uniform(static_cast<float>(101.0 * std::exp(1.0) - 1.0)), 10000.0, collector(c));
  emu.finish(collector(c));
  std::vector<TimeUs> first_pixel;
  for (const Event& e : c.events) {
    if (e.x == 0 && e.y == 0) first_pixel.push_back(e.t);
  }
  ASSERT_EQ(first_pixel.size(), 5u);
  for (std::size_t k = 0; k < first_pixel.size(); ++k) {
    // J(t) = 101 (1 + (e − 1) t/T) crosses 101 e^{0.2 (k+1)} at t = T (e^{0.2(k+1)} − 1)/(e − 1).
    const double expect = 10000.0 * (std::exp(0.2 * static_cast<double>(k + 1)) - 1.0) / (std::exp(1.0) - 1.0);
    EXPECT_NEAR(static_cast<double>(first_pixel[k]), expect, 1.5) << "crossing " << k;
  }
}

TEST(VideoEmulator, NoisySensorIsDeterministicAndConstantFramesGiveOnlyNoise) {
  EmulatorConfig cfg = EmulatorConfig::evk4();
  cfg.pixel.leak_rate_hz = 50.0;  // enough noise to see in 24×16 px × 0.2 s
  const auto run = [&](std::uint64_t seed) {
    EmulatorConfig c2 = cfg;
    c2.pixel.seed = seed;
    Collected c;
    VideoEmulator emu(c2, kGeom, uniform(300.0F));
    for (int k = 1; k <= 200; ++k) emu.add_frame(uniform(300.0F), 1000.0 * k, collector(c));
    emu.finish(collector(c));
    return c.events;
  };
  const std::vector<Event> a = run(7), b = run(7), d = run(8);
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].t, b[i].t);
    ASSERT_EQ(a[i].x, b[i].x);
    ASSERT_EQ(a[i].p, b[i].p);
  }
  EXPECT_NE(a.size(), d.size());
  // Leak events are ON; at 50 Hz per pixel over 384 px × 0.2 s, ≈ 3840 expected (± a few σ plus
  // the refractory and shot contributions).
  std::size_t on = 0;
  for (const Event& e : a) on += e.p ? 1 : 0;
  EXPECT_GT(static_cast<double>(on), 3840.0 - 5 * std::sqrt(3840.0));
}

TEST(VideoEmulator, BadFramesAreConfigErrors) {
  VideoEmulator emu(EmulatorConfig::clean(), kGeom, uniform(10.0F));
  const EventSink none = [](const OutputWindow&) {};
  EXPECT_THROW(emu.add_frame(std::vector<float>(5, 1.0F), 1000.0, none), ConfigError);
  std::vector<float> neg = uniform(10.0F);
  neg[3] = -1.0F;
  EXPECT_THROW(emu.add_frame(neg, 1000.0, none), ConfigError);
  emu.add_frame(uniform(10.0F), 1000.0, none);
  EXPECT_THROW(emu.add_frame(uniform(10.0F), 1000.0, none), ConfigError);
  EXPECT_THROW(VideoEmulator(EmulatorConfig::clean(), Geometry{0, 0}, {}), ConfigError);
}

}  // namespace
}  // namespace evlink::sim::emulator
