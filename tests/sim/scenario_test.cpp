// LED presets: their photometry (the calibration itself is end to end, in tests/apps/testbed/run_test.cpp).
#include "evlink/sim/scenario.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "evlink/core/error.hpp"
#include "evlink/render/analytic_renderer.hpp"
#include "evlink/render/footprint.hpp"

namespace evlink::sim {
namespace {

// Peak-pixel ON/OFF log contrast ln(1 + P/B) of an LED at range d under the reference
// conditions of docs/scenarios.md: EVK4, 8 mm f/2.8 focused at d, σ_lens 0.5 px, LED centred on
// a pixel, 10 klux daylight on an 18 % grey background.
double reference_contrast(LedType type, double d) {
  const LedConfig led = led_preset(type);
  render::SceneInstant s;
  s.camera.f_number = 2.8;
  s.camera.focus_distance_m = d;
  s.background.scene_lux = 10'000.0;
  s.background.reflectance = 0.18;
  render::Emitter e;
  e.position_w = render::backproject(s.camera, s.pose, {640.0, 360.0}, d);
  e.intensity_cd = led.intensity_cd;
  e.diameter_m = led.emitter_diameter_mm * 1e-3;
  e.profile = led.profile;
  s.transmitters.push_back(e);
  s.modulation.push_back(1.0);
  render::AnalyticRenderer r;
  std::vector<float> f(1);
  std::vector<float> b(1);
  r.render_footprint(s, 0, render::PixelRect{640, 360, 1, 1}, f);
  r.render_background(s, render::PixelRect{640, 360, 1, 1}, b);
  return std::log1p(f[0] / b[0]);
}

TEST(LedPresets, PeakContrastIsTheDocumentedTable) {
  // The presets are calibrated end to end on the emulated range sweep (docs/scenarios.md, "LED
  // presets"; tests/apps/testbed/run_test.cpp checks the outcome); this pins their photometry to
  // the contrasts of the table in docs/scenarios.md (inverse-square photometry itself is tested
  // with the renderers).
  const double ranges[] = {2, 12, 15, 18, 25, 40, 60};
  for (const LedType t : {LedType::kNormal, LedType::kBright}) {
    double previous = 1e9;
    for (const double d : ranges) {
      const double c = reference_contrast(t, d);
      std::printf("[ measured ] %s LED at %2.0f m: peak contrast %.2f\n", t == LedType::kNormal ? "normal" : "bright", d, c);
      EXPECT_LT(c, previous);
      previous = c;
    }
  }
  EXPECT_NEAR(reference_contrast(LedType::kNormal, 15.0), 1.30, 0.02);
  EXPECT_NEAR(reference_contrast(LedType::kNormal, 60.0), 0.16, 0.02);
  EXPECT_NEAR(reference_contrast(LedType::kBright, 60.0), 2.91, 0.05);
}

TEST(LedPresets, AreValidAndDistinct) {
  for (const LedType t : {LedType::kNormal, LedType::kBright, LedType::kCustom}) EXPECT_NO_THROW(validate(led_preset(t)));
  EXPECT_GT(led_preset(LedType::kBright).intensity_cd, 20.0 * led_preset(LedType::kNormal).intensity_cd);
  LedConfig bad = led_preset(LedType::kNormal);
  bad.profile = {render::RadialRing{0.5, 1.0}};
  EXPECT_THROW(validate(bad), ConfigError);
}

}  // namespace
}  // namespace evlink::sim
