// The sparse emulator end to end on analytic scenes: output contract, determinism, noise rates,
// edge response, low-pass, reconstruction against an independent ODE solution, ERC.
#include "evlink/sim/emulator/sparse_emulator.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "emulator_testing.hpp"
#include "evlink/core/error.hpp"

namespace evlink::sim::emulator {
namespace {

using testing::Collected;

SyntheticSource moving_blinking_scene(Geometry g, double bg_lux) {
  SyntheticSource src(g, bg_lux);
  SyntheticTransmitter tx = testing::gaussian_led(10.0, 0.45 * g.height, 3000.0, 1.8);
  tx.motion = SyntheticTransmitter::Motion::kLinear;
  tx.vx_px_per_s = 4000.0;
  tx.bits = {1, 0, 1, 1, 0, 0, 0, 1};
  tx.bit_period_us = 100.0;
  src.add(tx);
  return src;
}

TEST(SparseEmulator, OutputIsTimeSortedInContiguousWindows) {
  const SyntheticSource src = moving_blinking_scene(Geometry{96, 40}, 30.0);
  SparseEmulator emu(EmulatorConfig::evk4(), src);
  const Collected c = testing::run(emu, 20'000);
  ASSERT_GT(c.events.size(), 1000U);
  EXPECT_TRUE(is_time_sorted(c.events));
  ASSERT_EQ(c.windows.size(), 20U);
  TimeUs expect_begin = 0;
  for (const OutputWindow& w : c.windows) {
    EXPECT_EQ(w.t_begin, expect_begin);
    EXPECT_EQ(w.t_end, w.t_begin + 1000);
    expect_begin = w.t_end;
  }
  std::size_t at = 0;
  // Events of window i lie in [t_begin, t_end): check via the sink order.
  SparseEmulator again(EmulatorConfig::evk4(), src);
  again.generate(20'000, [&](const OutputWindow& w) {
    for (const Event& e : w.events) {
      EXPECT_GE(e.t, w.t_begin);
      EXPECT_LT(e.t, w.t_end);
      EXPECT_EQ(e, c.events[at++]);
      EXPECT_TRUE(e.p == 0 || e.p == 1);
    }
  });
  EXPECT_EQ(at, c.events.size());
  EXPECT_EQ(emu.stats().total_emitted(), c.events.size());
}

TEST(SparseEmulator, NoTwoEventsOfAPixelCloserThanTheRefractoryPeriod) {
  EmulatorConfig cfg = EmulatorConfig::evk4();
  cfg.pixel.shot_rate_dark_hz = 300.0;  // plenty of noise hitting lit pixels too
  cfg.pixel.shot_rate_bright_hz = 100.0;
  const SyntheticSource src = moving_blinking_scene(Geometry{96, 40}, 30.0);
  SparseEmulator emu(cfg, src);
  const Collected c = testing::run(emu, 20'000);
  const auto refr = static_cast<TimeUs>(cfg.pixel.refractory_us);
  std::size_t checked = 0;
  for (const auto& [index, evs] : testing::by_pixel(c.events, 96)) {
    for (std::size_t i = 1; i < evs.size(); ++i) {
      EXPECT_GE(evs[i].t - evs[i - 1].t, refr) << "pixel " << index;
      ++checked;
    }
  }
  EXPECT_GT(checked, 2000U);
  EXPECT_GT(emu.stats().noise_blind + emu.stats().shot_thinned, 0U);
}

TEST(SparseEmulator, SameSeedSameEventsAndChunkingDoesNotMatter) {
  const SyntheticSource src = moving_blinking_scene(Geometry{96, 40}, 30.0);
  EmulatorConfig cfg = EmulatorConfig::evk4();
  cfg.pixel.shot_rate_dark_hz = 200.0;
  SparseEmulator a(cfg, src);
  SparseEmulator b(cfg, src);
  const Collected ca = testing::run(a, 12'000);
  Collected cb;
  b.generate(3'000, testing::collector(cb));
  b.generate(3'000, testing::collector(cb));  // no-op
  b.generate(12'000, testing::collector(cb));
  EXPECT_EQ(ca.events, cb.events);
  EXPECT_EQ(ca.kinds, cb.kinds);
  cfg.pixel.seed = 99;
  SparseEmulator other(cfg, src);
  const Collected co = testing::run(other, 12'000);
  EXPECT_NE(ca.events, co.events);
}

TEST(SparseEmulator, ConstantSceneYieldsNoiseOnly) {
  // GIVEN a static background and no transmitter
  SyntheticSource src(Geometry{200, 100}, 40.0);
  // WHEN noise is off THEN nothing happens
  SparseEmulator quiet(testing::quiet_evk4(), src);
  EXPECT_TRUE(testing::run(quiet, 50'000).events.empty());
  // WHEN noise is on THEN every event is labelled noise
  SparseEmulator noisy(EmulatorConfig::noisy(), src);
  const Collected c = testing::run(noisy, 50'000);
  ASSERT_GT(c.events.size(), 1000U);
  for (EventKind k : c.kinds) EXPECT_NE(k, EventKind::kSignal);
}

TEST(SparseEmulator, NoiseRatesMatchTheConfiguredOnesWithin3Sigma) {
  // GIVEN a background with two irradiances (the shot rate depends on it) and hot pixels
  SyntheticSource src(Geometry{320, 200}, 0.0);
  src.set_background([](int x, int) { return x < 160 ? 0.5F : 200.0F; });
  EmulatorConfig cfg = EmulatorConfig::evk4();
  cfg.pixel.hot_pixel_fraction = 1e-3;
  cfg.pixel.refractory_us = 1.0;
  cfg.pixel.latency_us = 0.0;
  cfg.pixel.jitter_us = 0.0;
  SparseEmulator emu(cfg, src);
  // expected counts from the per-pixel rates
  const NoiseField& nf = emu.noise();
  double expect[4] = {0, 0, 0, 0};
  double shot_dark = 0.0;
  const double seconds = 2.0;
  for (std::uint32_t i = 0; i < 320U * 200U; ++i) {
    const double lux = (i % 320) < 160 ? 0.5 : 200.0;
    expect[1] += nf.leak_rate_hz(i) * seconds;
    expect[2] += nf.shot_rate_hz(i, lux) * seconds;
    expect[3] += nf.hot_rate_hz(i) * seconds;
    if ((i % 320) < 160) shot_dark += nf.shot_rate_hz(i, lux) * seconds;
  }
  // WHEN simulating 2 s
  const Collected c = testing::run(emu, 2'000'000);
  double got[4] = {0, 0, 0, 0};
  double got_shot_dark = 0.0;
  double on_shot = 0.0;
  for (std::size_t i = 0; i < c.events.size(); ++i) {
    got[static_cast<int>(c.kinds[i])] += 1.0;
    if (c.kinds[i] == EventKind::kShot) {
      on_shot += c.events[i].p;
      if (c.events[i].x < 160) got_shot_dark += 1.0;
    }
  }
  // THEN each kind's count is Poisson around its expectation (noise lost on blind pixels counted)
  const double lost = static_cast<double>(emu.stats().noise_blind);
  EXPECT_LT(lost, 50.0);
  EXPECT_EQ(got[0], 0.0);
  for (int k = 1; k <= 3; ++k) {
    EXPECT_NEAR(got[k], expect[k], 3.0 * std::sqrt(expect[k]) + lost) << "kind " << k;
  }
  EXPECT_NEAR(got_shot_dark, shot_dark, 3.0 * std::sqrt(shot_dark) + lost);
  EXPECT_GT(shot_dark, 10.0 * (expect[2] - shot_dark));  // the rate falls with irradiance
  EXPECT_NEAR(on_shot, 0.5 * got[2], 3.0 * std::sqrt(0.25 * got[2]));
  // leak events are ON
  for (std::size_t i = 0; i < c.events.size(); ++i) {
    if (c.kinds[i] == EventKind::kLeak) {
      ASSERT_EQ(c.events[i].p, 1);
    }
  }
}

TEST(SparseEmulator, NoiseDeadTimeOutlastingWindowsGivesTheRenewalRate) {
  // GIVEN a dark array where every pixel fires shot noise at r = 2 kHz and an accepted event
  // leaves it blind for τ = latency + refractory = 320 µs (no jitter): a third of the blind
  // periods run past the end of the 1 ms window, which no stored pixel state records
  SyntheticSource src(Geometry{40, 20}, 0.0);
  EmulatorConfig cfg = EmulatorConfig::evk4();
  cfg.pixel.leak_rate_hz = 0.0;
  cfg.pixel.hot_pixel_fraction = 0.0;
  cfg.pixel.shot_rate_dark_hz = 2000.0;
  cfg.pixel.shot_rate_bright_hz = 2000.0;
  cfg.pixel.shot_spread_decades = 0.0;
  cfg.pixel.latency_us = 20.0;
  cfg.pixel.jitter_us = 0.0;
  cfg.pixel.refractory_us = 300.0;
  SparseEmulator emu(cfg, src);
  const double seconds = 0.25;
  const Collected c = testing::run(emu, static_cast<TimeUs>(seconds * 1e6));
  // THEN the delivered rate per pixel is that of a Poisson process with dead time, r / (1 + r τ)
  const double r = 2000.0;
  const double tau = 320e-6;
  const double expect = 800.0 * seconds * r / (1.0 + r * tau);
  EXPECT_NEAR(static_cast<double>(c.events.size()), expect, 3.0 * std::sqrt(expect));
  // (every draw is either delivered or lost on a blind pixel)
  const double drawn = static_cast<double>(c.events.size() + emu.stats().noise_blind);
  EXPECT_NEAR(drawn, 800.0 * seconds * r, 3.0 * std::sqrt(800.0 * seconds * r));
  // AND no pixel fires again before its blind period is over, across window ends too
  std::size_t across = 0;
  for (const auto& [index, evs] : testing::by_pixel(c.events, 40)) {
    for (std::size_t i = 1; i < evs.size(); ++i) {
      ASSERT_GE(evs[i].t - evs[i - 1].t, 319) << "pixel " << index;
      across += (evs[i].t / 1000 != evs[i - 1].t / 1000) ? 1U : 0U;
    }
  }
  EXPECT_GT(across, 10000U);
  // AND noise alone gives no pixel a stored state
  EXPECT_EQ(emu.stored_pixels(), 0U);
  const PixelState p = emu.pixel(3, 4);
  EXPECT_EQ(p.v, p.u_bg);
  EXPECT_EQ(p.v_ref, p.u_bg);
}

TEST(SparseEmulator, OnlyPixelsTheLightChangesGetAStoredState) {
  // GIVEN a noisy array with an LED crossing part of it
  const Geometry g{96, 40};
  const SyntheticSource src = moving_blinking_scene(g, 30.0);
  EmulatorConfig cfg = EmulatorConfig::evk4();
  cfg.pixel.shot_rate_dark_hz = 300.0;
  SparseEmulator emu(cfg, src);
  const Collected c = testing::run(emu, 10'000);
  // THEN stored states are a band around the LED's path (x from 10 to 50 px, σ = 1.8 px), and
  // the noise elsewhere left none
  ASSERT_GT(emu.stored_pixels(), 100U);
  EXPECT_LE(emu.stored_pixels(), 16U * 70U);
  std::size_t moved = 0;
  for (std::uint16_t y = 0; y < g.height; ++y) {
    for (std::uint16_t x = 0; x < g.width; ++x) {
      const PixelState p = emu.pixel(x, y);
      if (p.v == p.u_bg && p.v_ref == p.u_bg) continue;
      ++moved;
      EXPECT_TRUE(std::abs(y - 0.45 * g.height) < 8.0 && x < 70) << x << "," << y;
    }
  }
  EXPECT_GT(moved, 100U);
  std::size_t noise = 0;
  for (EventKind k : c.kinds) noise += k != EventKind::kSignal ? 1U : 0U;
  EXPECT_GT(noise, 300U);  // ≈ 9.7 Hz × 3840 px × 10 ms
}

TEST(SparseEmulator, LedEdgeOfContrastCGivesCOverThetaEventsPerCoveredPixel) {
  // GIVEN a static LED switched on once at t = 1 ms, ideal low-pass pixel (no blind time)
  SyntheticSource src(Geometry{40, 40}, 50.0);
  SyntheticTransmitter tx = testing::gaussian_led(20.3, 19.6, 5000.0, 2.5);
  tx.start_us = 1000.0;
  src.add(tx);
  const EmulatorConfig cfg = testing::ideal_lowpass_config();
  SparseEmulator emu(cfg, src);
  const Collected c = testing::run(emu, 30'000);
  const auto per_pixel = testing::by_pixel(c.events, 40);
  // THEN each pixel fires floor(C/θ) ON events (C its own contrast, θ its own threshold)
  int covered = 0;
  int exact = 0;
  for (int y = 0; y < 40; ++y) {
    for (int x = 0; x < 40; ++x) {
      const double on_lux = src.irradiance(x, y, 2000.0);
      const double contrast = std::log((on_lux + 1.0) / 51.0);
      const auto index = static_cast<std::uint32_t>(y * 40 + x);
      const double theta = emu.model().threshold_on(index);
      const auto it = per_pixel.find(index);
      const std::size_t n = it == per_pixel.end() ? 0 : it->second.size();
      if (contrast < theta) {
        EXPECT_EQ(n, 0U);
        continue;
      }
      ++covered;
      const double expected = std::floor(contrast / theta);
      EXPECT_NEAR(static_cast<double>(n), expected, 1.0) << x << "," << y;
      exact += static_cast<double>(n) == expected;
      for (const Event& e : it->second) EXPECT_EQ(e.p, 1);
    }
  }
  EXPECT_GT(covered, 50);
  EXPECT_GE(exact, covered - 2);
}

TEST(SparseEmulator, DimTenKilohertzLedIsLowPassed) {
  // GIVEN the same 10 kHz square wave (50 µs half-period) and the same contrast, bright and dim
  auto events_per_edge = [](double scale) {
    SyntheticSource src(Geometry{21, 21}, 20.0 * scale);
    SyntheticTransmitter tx = testing::gaussian_led(10.0, 10.0, 400.0 * scale, 1.5);
    tx.bits = {1, 0};
    tx.bit_period_us = 50.0;
    src.add(tx);
    SparseEmulator emu(testing::quiet_evk4(), src);
    Collected c;
    emu.generate(5'000, nullptr);  // settle
    emu.generate(25'000, testing::collector(c));
    std::size_t centre = 0;
    for (const Event& e : c.events) centre += (e.x == 10 && e.y == 10);
    return static_cast<double>(centre) / (20'000.0 / 50.0);
  };
  const double bright = events_per_edge(100.0);  // LED 40 klux: f_c at the 12 kHz clamp
  const double dim = events_per_edge(0.5);       // LED 200 lux: f_c ≈ 0.8 kHz
  // THEN the bright one follows the edges and the dim one fades
  EXPECT_GE(bright, 1.0);
  EXPECT_LT(dim, 0.3 * bright);
}

TEST(SparseEmulator, EventsReconstructTheLowPassedLogIntensityOfAMovingLed) {
  // GIVEN a blinking LED moving at 10,000 px/s, ideal pixel with low-pass and mismatch
  SyntheticSource src(Geometry{60, 16}, 30.0);
  SyntheticTransmitter tx = testing::gaussian_led(5.0, 8.0, 2000.0, 2.0);
  tx.motion = SyntheticTransmitter::Motion::kLinear;
  tx.vx_px_per_s = 10'000.0;
  tx.bits = {1, 0, 0, 1, 1, 0, 1};
  tx.bit_period_us = 50.0;
  src.add(tx);
  const EmulatorConfig cfg = testing::ideal_lowpass_config();
  SparseEmulator emu(cfg, src);
  const Collected c = testing::run(emu, 5'000);
  const auto per_pixel = testing::by_pixel(c.events, 60);
  std::vector<TimeUs> times;
  for (TimeUs t = 25; t <= 5000; t += 25) times.push_back(t);
  int checked = 0;
  for (const auto& [x, y] : std::vector<std::pair<int, int>>{{20, 8}, {30, 7}, {31, 9}, {40, 10}, {45, 8}}) {
    // reference V from RK4 on the true irradiance
    const std::vector<double> v = testing::reference_v(src, emu.model(), x, y, times, 10);
    const auto index = static_cast<std::uint32_t>(y * 60 + x);
    const double th_on = emu.model().threshold_on(index);
    const double th_off = emu.model().threshold_off(index);
    const std::vector<Event>& evs = per_pixel.at(index);
    ASSERT_GT(evs.size(), 10U);
    double recon = std::log(30.0 + cfg.pixel.dark_lux);
    std::size_t e = 0;
    for (std::size_t i = 0; i < times.size(); ++i) {
      for (; e < evs.size() && evs[e].t < times[i]; ++e) recon += evs[e].p ? th_on : -th_off;
      // THEN Σ ±θ stays within one threshold of V (plus the step-interpolation tolerance)
      EXPECT_LT(v[i] - recon, th_on + 0.03) << x << "," << y << " t " << times[i];
      EXPECT_GT(v[i] - recon, -th_off - 0.03) << x << "," << y << " t " << times[i];
      ++checked;
    }
  }
  EXPECT_EQ(checked, 5 * 200);
}

TEST(SparseEmulator, RampsAreIntegratedExactlyAndOptionallyAsSteps) {
  // GIVEN a blinking LED with 2 µs rise and fall times
  SyntheticSource src(Geometry{24, 24}, 100.0);
  SyntheticTransmitter tx = testing::gaussian_led(12.0, 11.5, 6000.0, 2.0);
  tx.bits = {1, 0, 0, 1, 0, 1, 1, 0};
  tx.bit_period_us = 100.0;
  tx.rise_us = 2.0;
  src.add(tx);
  EmulatorConfig exact = testing::quiet_evk4();
  exact.pixel.jitter_us = 0.0;
  auto count = [&](const EmulatorConfig& c) {
    SparseEmulator e(c, src);
    return static_cast<double>(testing::run(e, 10'000).events.size());
  };
  // WHEN the ramps are integrated piece by piece (default) THEN refining the pieces changes little
  EmulatorConfig fine = exact;
  fine.max_log_step = 0.03;
  fine.max_pieces = 4096;
  const double n_exact = count(exact);
  ASSERT_GT(n_exact, 1000.0);
  EXPECT_NEAR(count(fine), n_exact, 0.002 * n_exact);
  // WHEN short ramps are taken as mid-ramp steps THEN the count moves by a few per cent only
  // (the bandwidth rises during the ramp, which a step misses)
  EmulatorConfig as_step = exact;
  as_step.max_ramp_relaxation = 0.2;
  EXPECT_NEAR(count(as_step), n_exact, 0.04 * n_exact);
}

TEST(SparseEmulator, RateLimitDropsWhatExceedsItAndCountsIt) {
  const SyntheticSource src = moving_blinking_scene(Geometry{96, 40}, 30.0);
  EmulatorConfig cfg = testing::quiet_evk4();
  SparseEmulator free_run(cfg, src);
  const Collected all = testing::run(free_run, 10'000);
  cfg.sensor.erc_max_rate_eps = 5e5;  // 100 events per 200 µs period
  cfg.sensor.erc_period_us = 200;
  SparseEmulator limited(cfg, src);
  const Collected kept = testing::run(limited, 10'000);
  ASSERT_LT(kept.events.size(), all.events.size());
  EXPECT_EQ(kept.events.size() + limited.stats().erc_dropped, all.events.size());
  std::map<TimeUs, int> per_period;
  for (const Event& e : kept.events) ++per_period[e.t / 200];
  for (const auto& [p, n] : per_period) EXPECT_LE(n, 100) << "period " << p;
  EXPECT_TRUE(is_time_sorted(kept.events));
}

TEST(SparseEmulator, InvalidConfigurationsNameTheField) {
  const SyntheticSource src(Geometry{8, 8}, 10.0);
  auto field_of = [&](auto mutate) {
    EmulatorConfig c = EmulatorConfig::evk4();
    mutate(c);
    try {
      SparseEmulator e(c, src);
    } catch (const ConfigError& err) {
      return err.field();
    }
    return std::string("none");
  };
  EXPECT_EQ(field_of([](EmulatorConfig& c) { c.pixel.threshold_on = 0.0; }), "pixel.threshold_on");
  EXPECT_EQ(field_of([](EmulatorConfig& c) { c.pixel.refractory_us = -1.0; }), "pixel.refractory_us");
  EXPECT_EQ(field_of([](EmulatorConfig& c) { c.pixel.cutoff_min_hz = 1e5; }), "pixel.cutoff_min_hz");
  EXPECT_EQ(field_of([](EmulatorConfig& c) { c.pixel.shot_on_fraction = 2.0; }), "pixel.shot_on_fraction");
  EXPECT_EQ(field_of([](EmulatorConfig& c) { c.window_us = 0; }), "window_us");
  EXPECT_EQ(field_of([](EmulatorConfig& c) {
              c.sensor.erc_max_rate_eps = 1e6;
              c.sensor.erc_period_us = 300;
            }),
            "sensor.erc_period_us");
  EXPECT_EQ(field_of([](EmulatorConfig&) {}), "none");
  EXPECT_THROW((void)EmulatorConfig::preset("evk5"), ConfigError);
  EXPECT_NO_THROW((void)EmulatorConfig::preset("clean"));
  SparseEmulator e(EmulatorConfig::evk4(), src);
  EXPECT_THROW(e.generate(1500, nullptr), ConfigError);
}

}  // namespace
}  // namespace evlink::sim::emulator
