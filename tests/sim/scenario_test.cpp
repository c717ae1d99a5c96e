// LED presets: the calibration that lets the range sweep show what the paper measured.
#include "evlink/sim/scenario.hpp"

#include <gtest/gtest.h>

#include <cmath>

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

TEST(LedPresets, NormalFadesPastFifteenMetresBrightReachesSixty) {
  constexpr double kFade = 0.5;  // contrast at which decoding starts to fail (2 × θ ≈ 0.25)
  EXPECT_GT(reference_contrast(LedType::kNormal, 12.0), kFade);
  EXPECT_NEAR(reference_contrast(LedType::kNormal, 15.0), kFade, 0.08);
  EXPECT_LT(reference_contrast(LedType::kNormal, 18.0), kFade);
  EXPECT_LT(reference_contrast(LedType::kNormal, 60.0), 0.1);
  EXPECT_GT(reference_contrast(LedType::kBright, 60.0), kFade);
  EXPECT_GT(reference_contrast(LedType::kBright, 60.0), 1.5 * reference_contrast(LedType::kNormal, 18.0));
  // Near the camera both LEDs are far above threshold.
  EXPECT_GT(reference_contrast(LedType::kNormal, 2.0), 2.0);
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
