// Flickering distractors as modulated static sources of SceneSource: background split, sample
// instants and their interpolation tolerance, events at the flicker frequency inside the
// footprint only, steady lamps silent, sparse work, bright_lights.yaml accepted.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "evlink/core/error.hpp"
#include "evlink/sim/emulator/sparse_emulator.hpp"
#include "evlink/sim/scenario_loader.hpp"
#include "evlink/sim/scene_source.hpp"

namespace evlink::sim {
namespace {

namespace fs = std::filesystem;
using emulator::Side;

constexpr double kFlickerHz = 100.0;
constexpr double kDepth = 0.8;
constexpr double kPhaseDeg = 30.0;

// bright_lights' camera and night backdrop; a static LED far from two lamps: steady at
// (400, 300), flickering at 100 Hz at (800, 300).
Scenario lamps(double duration_us) {
  Scenario s = load_scenario(fs::path(EVLINK_SOURCE_DIR) / "scenarios/paper/bright_lights.yaml");
  s.duration_us = static_cast<TimeUs>(duration_us);
  s.transmitters[0].motion = StaticMotionConfig{Eigen::Vector2d(150.0, 620.0), 6.0, std::nullopt};
  s.background.distractors.clear();
  DistractorConfig steady;
  steady.position_px = Eigen::Vector2d(400.0, 300.0);
  steady.range_m = 10.0;
  steady.intensity_cd = 150.0;
  steady.diameter_mm = 60.0;
  DistractorConfig flicker = steady;
  flicker.position_px = Eigen::Vector2d(800.0, 300.0);
  flicker.flicker_hz = kFlickerHz;
  flicker.flicker_depth = kDepth;
  flicker.phase_deg = kPhaseDeg;
  s.background.distractors = {steady, flicker};
  return s;
}

render::PixelRect lamp_box(const Scene& scene, std::size_t d) {
  return render::footprint_bounds(render::footprint_shape(scene.camera(), scene.camera_pose(0.0), scene.distractor(d)));
}

bool inside(const render::PixelRect& r, int x, int y, int margin = 0) {
  return x >= r.x - margin && x < r.x + r.width + margin && y >= r.y - margin && y < r.y + r.height + margin;
}

TEST(SceneSourceFlicker, FlickeringLampIsAnExtraSourceAndItsConstantPartStaysInTheBackground) {
  const Scene scene(lamps(20'000.0));
  const SceneSource src(scene);
  ASSERT_EQ(scene.transmitter_count(), 1U);
  ASSERT_EQ(src.transmitter_count(), 2U);  // the LED, then the flickering lamp; the steady one is B
  ASSERT_EQ(src.flicker_count(), 1U);
  EXPECT_EQ(src.distractor_of(1), 1U);

  std::vector<float> bg(1280 * 720);
  src.background(bg);
  const double backdrop = scene.backdrop_lux();
  const render::FootprintShape peak = render::footprint_shape(scene.camera(), scene.camera_pose(0.0), scene.distractor(1));
  const auto cx = static_cast<int>(std::lround(peak.centre_px.x()));
  const auto cy = static_cast<int>(std::lround(peak.centre_px.y()));
  EXPECT_GT(bg[400 + 300 * 1280], 10.0 * backdrop);  // steady lamp rendered into B

  // At every instant B + m·scale·stencil is the scene's lamp at its flicker level, pixel by pixel.
  const render::PixelRect box = render::footprint_bounds(peak);
  std::vector<float> lamp(box.area(), 0.0f);
  render::add_footprint(peak, box, lamp);
  for (const double t : {0.0, 1'234.5, 2'500.0, 7'777.0}) {
    const emulator::TransmitterSample s = src.transmitter(1, t, Side::kAfter);
    const emulator::TransmitterSample sb = src.transmitter(1, t, Side::kBefore);
    EXPECT_EQ(s.modulation, sb.modulation);  // smooth: no one-sided values
    EXPECT_EQ(s.x_px, peak.centre_px.x());
    const double m = scene.distractor_modulation(1, t);
    for (int dy = -3; dy <= 3; ++dy) {
      for (int dx = -3; dx <= 3; ++dx) {
        const int x = cx + dx;
        const int y = cy + dy;
        const double want = backdrop + m * lamp[static_cast<std::size_t>((y - box.y) * box.width + (x - box.x))];
        const double got = bg[static_cast<std::size_t>(y * 1280 + x)] + s.irradiance_at(x, y);  // m · scale · F
        EXPECT_NEAR(got, want, 1e-5 * want) << "t " << t << " px " << x << "," << y;
      }
    }
  }
}

TEST(SceneSourceFlicker, SampleInstantsKeepTheLinearInterpolantWithinTheTolerance) {
  for (const double tol : {5e-4, 1e-4, 2e-3}) {
    const Scene scene(lamps(20'000.0));
    SceneSource::Config c;
    c.flicker_tolerance = tol;
    const SceneSource src(scene, c);
    const int n = src.samples_per_period(1);
    EXPECT_EQ(n % 2, 0);
    EXPECT_GE(n, 4);
    if (tol == 5e-4) {
      EXPECT_EQ(n, 64);  // the documented default for depth 0.8
    }
    std::vector<double> b;
    src.breakpoints(0.0, 20'000.0, b);
    // The LED's own breakpoints are mixed in: keep the lamp's (spacing 1 / (N f)).
    const double h = 1e6 / (kFlickerHz * n);
    std::vector<double> lamp;
    const double offset = kPhaseDeg / 180.0 / kFlickerHz * 1e6;
    for (double t : b) {
      const double k = (t + offset) / h;
      if (std::abs(k - std::round(k)) < 1e-6) lamp.push_back(t);
    }
    std::sort(lamp.begin(), lamp.end());
    ASSERT_EQ(lamp.size(), static_cast<std::size_t>(2 * n));  // two periods in 20 ms
    double worst = 0.0;
    double at_extreme = 1.0;
    for (std::size_t k = 0; k + 1 < lamp.size(); ++k) {
      const double ta = lamp[k];
      const double tb = lamp[k + 1];
      EXPECT_NEAR(tb - ta, h, 1e-9 * h);
      const double ma = scene.distractor_modulation(1, ta);
      const double mb = scene.distractor_modulation(1, tb);
      at_extreme = std::min({at_extreme, std::abs(ma - 1.0), std::abs(ma - (1.0 - kDepth))});
      for (int q = 1; q < 16; ++q) {
        const double t = ta + (tb - ta) * q / 16.0;
        worst = std::max(worst, std::abs(ma + (mb - ma) * q / 16.0 - scene.distractor_modulation(1, t)));
      }
    }
    EXPECT_LE(worst, tol) << "tol " << tol;
    EXPECT_GT(worst, 0.5 * tol) << "tol " << tol;  // and N is not much larger than needed
    EXPECT_LT(at_extreme, 1e-12);                  // peaks and troughs are samples
  }
  const Scene scene(lamps(20'000.0));
  SceneSource::Config bad;
  bad.flicker_tolerance = 0.0;
  EXPECT_THROW((SceneSource{scene, bad}), ConfigError);
}

TEST(SceneSourceFlicker, FlickeringLampMakesEventsAtItsFrequencyInsideItsFootprintOnly) {
  constexpr double kPeriodUs = 1e6 / kFlickerHz;
  constexpr int kPeriods = 6;
  const Scene scene(lamps(kPeriods * kPeriodUs));
  const SceneSource src(scene);
  // Noise-free, no low-pass, no latency: every event is a crossing of the lamp's (or the LED's)
  // light, stamped at its instant.
  emulator::SparseEmulator emu(emulator::EmulatorConfig::clean(), src);
  const render::PixelRect flicker_box = lamp_box(scene, 1);
  const render::PixelRect steady_box = lamp_box(scene, 0);
  const render::PixelRect led_box = render::footprint_bounds(scene.transmitter(0).footprint(0.0));
  ASSERT_FALSE(inside(led_box, flicker_box.x, flicker_box.y, 2));

  std::vector<int> on(kPeriods, 0);
  std::vector<int> off(kPeriods, 0);
  int stray = 0;
  int steady_events = 0;
  int wrong_polarity = 0;
  const double phase = kPhaseDeg * std::numbers::pi / 180.0;
  emu.generate(static_cast<TimeUs>(kPeriods * kPeriodUs), [&](const emulator::OutputWindow& w) {
    for (const Event& e : w.events) {
      if (inside(led_box, e.x, e.y)) continue;
      if (inside(steady_box, e.x, e.y)) ++steady_events;
      if (!inside(flicker_box, e.x, e.y)) {
        ++stray;
        continue;
      }
      const auto period = static_cast<std::size_t>(static_cast<double>(e.t) / kPeriodUs);
      (e.p ? on : off)[period] += 1;
      // θ mod π in (0, π/2): sin² rising, lamp dimming → OFF; in (π/2, π) → ON. Stamps are the
      // crossing floored to 1 µs: skip the µs next to an extremum.
      const double theta = std::numbers::pi * kFlickerHz * (static_cast<double>(e.t) + 0.5) * 1e-6 + phase;
      const double r = std::fmod(theta, std::numbers::pi);
      const double guard = std::numbers::pi * kFlickerHz * 1.5e-6;
      const bool near_extreme = r < guard || std::abs(r - 0.5 * std::numbers::pi) < guard || r > std::numbers::pi - guard;
      if (e.t > 0 && !near_extreme && (e.p == 1) != (r > 0.5 * std::numbers::pi)) ++wrong_polarity;
    }
  });
  EXPECT_EQ(stray, 0);
  EXPECT_EQ(steady_events, 0);  // a steady lamp is background: constant light, no events
  EXPECT_EQ(wrong_polarity, 0);
  // After the start-up period every period has the same ON and OFF counts (± 2 %), and a
  // clean symmetric sensor makes as many ON as OFF events.
  ASSERT_GT(on[1], 1000);
  for (int p = 2; p < kPeriods; ++p) {
    EXPECT_NEAR(on[p], on[1], 0.02 * on[1]) << "period " << p;
    EXPECT_NEAR(off[p], off[1], 0.02 * off[1]) << "period " << p;
  }
  EXPECT_NEAR(on[3], off[3], 0.03 * on[3]);

  // Sparse work: only pixels under the lamp or the LED were ever integrated (a pixel never
  // driven keeps t = 0 with no noise).
  int touched = 0;
  int outside = 0;
  for (std::uint16_t y = 0; y < 720; ++y) {
    for (std::uint16_t x = 0; x < 1280; ++x) {
      if (emu.pixel(x, y).t == 0.0) continue;
      ++touched;
      if (!inside(flicker_box, x, y) && !inside(led_box, x, y)) ++outside;
    }
  }
  EXPECT_EQ(outside, 0);
  EXPECT_GT(touched, 0);
  EXPECT_LE(static_cast<std::size_t>(touched), flicker_box.area() + led_box.area());
}

TEST(SceneSourceFlicker, SteadyLampsAddNoSourceAndEgoMotionIsRefusedByName) {
  Scenario sc = lamps(20'000.0);
  sc.background.distractors[1].flicker_depth = 0.0;  // a 100 Hz lamp without depth is steady
  const Scene steady(sc);
  EXPECT_EQ(SceneSource(steady).transmitter_count(), 1U);
  sc.camera.velocity_m_s = Eigen::Vector3d(0.1, 0.0, 0.0);
  const Scene moving(sc);
  try {
    const SceneSource src(moving);
    ADD_FAILURE() << "ego-motion accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("ego-motion"), std::string::npos) << e.what();
  }
}

TEST(SceneSourceFlicker, BrightLightsScenarioIsAccepted) {
  Scenario sc = load_scenario(fs::path(EVLINK_SOURCE_DIR) / "scenarios/paper/bright_lights.yaml");
  sc.duration_us = 5'000;
  const Scene scene(sc);
  const SceneSource src(scene);
  EXPECT_EQ(src.transmitter_count(), scene.transmitter_count() + 2);  // two mains lamps
  EXPECT_EQ(src.distractor_of(scene.transmitter_count()), 1U);
  EXPECT_EQ(src.distractor_of(scene.transmitter_count() + 1), 2U);
  emulator::SparseEmulator emu(sc.emulator_config, src);
  std::size_t events = 0;
  emu.generate(5'000, [&](const emulator::OutputWindow& w) { events += w.events.size(); });
  EXPECT_GT(events, 0U);
  // Sparse work: pixel-steps ≤ grid steps × the sources' stencil areas (a lamp drives only its
  // stencil). Grid steps: one per node, plus at most two per window for the LED's 0.8 px/ms.
  std::vector<double> b;
  src.breakpoints(0.0, 5'000.0, b);
  std::size_t area = 0;
  for (std::size_t i = 0; i < src.transmitter_count(); ++i) {
    const emulator::TransmitterSample smp = src.transmitter(i, 0.0, Side::kAfter);
    area += static_cast<std::size_t>(smp.stencil.width) * smp.stencil.height;
  }
  EXPECT_LE(emu.stats().steps, (b.size() + 3 * 5) * area);
}

}  // namespace
}  // namespace evlink::sim
