// Scene: camera ego-motion, transmitter views, distractor flicker, renderer choice.
#include "evlink/sim/scene.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "evlink/core/error.hpp"
#include "evlink/render/analytic_renderer.hpp"
#include "evlink/sim/scenario_loader.hpp"

namespace evlink::sim {
namespace {

Scenario base() {
  Scenario s;
  s.duration_us = 100'000;
  TransmitterConfig t;
  t.message = "scene";
  t.motion = StaticMotionConfig{Eigen::Vector2d(639.5, 359.5), 5.0, std::nullopt};  // on the axis
  s.transmitters.push_back(t);
  return s;
}

TEST(Scene, EgoRotationSweepsAStaticLedAcrossTheImage) {
  Scenario s = base();
  s.camera.rotation_rate_deg_s = Eigen::Vector3d(0.0, 10.0, 0.0);  // pan about the camera's y axis
  const Scene scene(s);
  EXPECT_FALSE(scene.background_static());
  const double f = render::focal_px(scene.camera());
  const double w = 10.0 * M_PI / 180.0;
  for (const double t : {0.0, 10'000.0, 50'000.0}) {
    const Eigen::Vector2d p = scene.transmitter(0).position_px(t);
    // Rotating the camera by +θ about y moves a point at the centre to u = c_x − f tan θ.
    EXPECT_NEAR(p.x(), 639.5 - f * std::tan(w * t * 1e-6), 1e-6);
    EXPECT_NEAR(p.y(), 359.5, 1e-9);
  }
  EXPECT_NEAR(scene.transmitter(0).velocity_px_s(0.0).x(), -f * w, 1e-3 * f * w);
}

TEST(Scene, EgoTranslationProducesParallax) {
  Scenario s = base();
  s.camera.velocity_m_s = Eigen::Vector3d(1.0, 0.0, 0.0);
  const Scene scene(s);
  // A point 5 m ahead moves left by f·v/z px/s while the camera moves right.
  EXPECT_NEAR(scene.transmitter(0).velocity_px_s(1000.0).x(), -render::focal_px(scene.camera()) / 5.0, 1e-3);
}

TEST(Scene, FootprintAndModulationMatchTheTransmitter) {
  const Scene scene(base());
  const TransmitterModel& tx = scene.transmitter(0);
  for (double t = 0.0; t < 20'000.0; t += 37.5) {
    EXPECT_EQ(tx.footprint(t).centre_px, tx.position_px(t));
    EXPECT_EQ(scene.instant(t).modulation[0], tx.modulation(t));
  }
  EXPECT_TRUE(scene.background_static());
  EXPECT_EQ(tx.bit_edges().size(), tx.schedule().frame_bits().size() + 1);
}

TEST(Scene, ScintillationIsLogNormalLinearBetweenKnotsAndSeeded) {
  // GIVEN the LED steady (σ = 0) and fluctuating (σ = 0.3 at 500 knots/s) over 2 s
  Scenario s = base();
  s.duration_us = 2'000'000;
  const Scene steady(s);
  s.transmitters[0].scintillation_sigma = 0.3;
  s.transmitters[0].scintillation_hz = 500.0;
  const Scene scene(s);
  const TransmitterModel& tx = scene.transmitter(0);
  // THEN steady light is the modulation itself, with the schedule's breakpoints only
  for (const double t : {0.0, 1234.5, 50'000.0}) {
    EXPECT_EQ(steady.transmitter(0).light(t), steady.transmitter(0).modulation(t));
  }
  EXPECT_EQ(steady.transmitter(0).breakpoints().size(), steady.transmitter(0).schedule().breakpoints().size());
  // ln(fluctuation) at the knots (2 ms apart) has mean 0 and standard deviation σ (1000 knots:
  // the mean within 3 standard errors, the deviation within 10 %)
  double sum = 0.0;
  double sum2 = 0.0;
  const int n = 1000;
  for (int k = 0; k < n; ++k) {
    const double v = std::log(tx.fluctuation(2000.0 * k));
    sum += v;
    sum2 += v * v;
  }
  const double mean = sum / n;
  const double sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_LT(std::abs(mean), 3.0 * 0.3 / std::sqrt(static_cast<double>(n)));
  EXPECT_NEAR(sd, 0.3, 0.03);
  // ln is linear between knots, and light = modulation × fluctuation
  for (int k = 0; k < 50; ++k) {
    const double a = std::log(tx.fluctuation(2000.0 * k));
    const double b = std::log(tx.fluctuation(2000.0 * (k + 1)));
    EXPECT_NEAR(std::log(tx.fluctuation(2000.0 * k + 500.0)), 0.75 * a + 0.25 * b, 1e-12);
    EXPECT_DOUBLE_EQ(tx.light(2000.0 * k + 700.0), tx.modulation(2000.0 * k + 700.0) * tx.fluctuation(2000.0 * k + 700.0));
  }
  // the breakpoints are sorted and hold every knot and every modulation breakpoint
  const std::span<const double> br = tx.breakpoints();
  EXPECT_TRUE(std::is_sorted(br.begin(), br.end()));
  for (const double b : tx.schedule().breakpoints()) EXPECT_TRUE(std::binary_search(br.begin(), br.end(), b)) << b;
  for (int k = 1; k < 1000; ++k) EXPECT_TRUE(std::binary_search(br.begin(), br.end(), 2000.0 * k)) << k;
  // the same scenario seed gives the same fluctuation, another seed another one
  const Scene again(s);
  s.seed += 1;
  const Scene other(s);
  EXPECT_EQ(again.transmitter(0).fluctuation(12'345.0), tx.fluctuation(12'345.0));
  EXPECT_NE(other.transmitter(0).fluctuation(12'345.0), tx.fluctuation(12'345.0));
  // and out-of-range values name their field
  s.transmitters[0].scintillation_sigma = -0.1;
  EXPECT_THROW({ const Scene bad(s); }, ConfigError);
}

TEST(Scene, DistractorsFlickerAtTheirMainsFrequency) {
  Scenario s = base();
  DistractorConfig lamp;
  lamp.flicker_hz = 100.0;
  lamp.flicker_depth = 1.0;
  s.background.distractors.push_back(lamp);
  const Scene scene(s);
  EXPECT_FALSE(scene.background_static());
  const double peak = scene.instant(0.0).distractors[0].intensity_cd;
  EXPECT_DOUBLE_EQ(peak, lamp.intensity_cd);
  EXPECT_NEAR(scene.instant(5'000.0).distractors[0].intensity_cd, 0.0, 1e-9 * peak);  // half a period
  EXPECT_NEAR(scene.instant(10'000.0).distractors[0].intensity_cd, peak, 1e-9 * peak);
  EXPECT_NEAR(scene.instant(2'500.0).distractors[0].intensity_cd, 0.5 * peak, 1e-9 * peak);
}

TEST(Scene, BackdropIsTheCameraEquationOfIlluminancePlusDaylight) {
  Scenario s = base();
  s.background.illuminance_lux = 300.0;
  s.background.daylight_lux = 700.0;
  s.background.reflectance = 0.5;
  const Scene scene(s);
  EXPECT_NEAR(scene.backdrop_lux(), 0.5 * 1000.0 * 0.9 / (4.0 * 2.8 * 2.8), 1e-12);
  auto r = scene.make_renderer();
  EXPECT_EQ(r->name(), "analytic");
  std::vector<float> out(4);
  r->render_background(scene.instant(0.0), render::PixelRect{0, 0, 2, 2}, out);
  EXPECT_NEAR(out[0], scene.backdrop_lux(), 1e-5);
}

TEST(Scene, StencilIsTheFootprintAtAnySubPixelPosition) {
  Scenario s = base();
  s.transmitters[0].motion = LinearMotionConfig{};
  const Scene scene(s);
  const TransmitterModel& tx = scene.transmitter(0);
  for (const double t : {0.0, 123.4, 5678.9}) {
    const Eigen::Vector2d c = tx.position_px(t);
    const render::PixelRect rect{static_cast<int>(c.x()) - 8, static_cast<int>(c.y()) - 8, 16, 16};
    std::vector<float> out(rect.area(), 0.0f);
    tx.add_stencil(t, rect, out);
    double sum = 0.0;
    double mx = 0.0;
    for (int j = 0; j < rect.height; ++j) {
      for (int i = 0; i < rect.width; ++i) {
        sum += out[static_cast<std::size_t>(j * rect.width + i)];
        mx += out[static_cast<std::size_t>(j * rect.width + i)] * (rect.x + i);
      }
    }
    EXPECT_NEAR(sum, tx.footprint(t).flux_lux_px2, 1e-4 * sum);
    EXPECT_NEAR(mx / sum, c.x(), 0.01);
  }
}

TEST(Scene, InvalidScenarioIsRejectedBeforeAnythingRuns) {
  Scenario s = base();
  s.transmitters[0].bit_rate_hz = -3.0;
  EXPECT_THROW(Scene{s}, ConfigError);
  s = base();
  s.transmitters.clear();
  EXPECT_THROW(Scene{s}, ConfigError);
}

}  // namespace
}  // namespace evlink::sim
