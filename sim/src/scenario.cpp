// Scenario defaults, LED presets and validation. Preset calibration: docs/scenarios.md.
#include "evlink/sim/scenario.hpp"

#include <cmath>
#include <string>

#include "evlink/core/error.hpp"

namespace evlink::sim {
namespace {

bool finite2(const Eigen::Vector2d& v) { return v.allFinite(); }
bool finite3(const Eigen::Vector3d& v) { return v.allFinite(); }

}  // namespace

LedConfig led_preset(LedType type) {
  LedConfig led;
  led.type = type;
  if (type == LedType::kBright) {
    // High-power LED behind a small lens: 30 cd, 8 mm aperture, brighter core (inner 40 % of the
    // radius at 4× the radiance of the rim). Calibrated on the emulated range sweep: still read
    // at 60 m, as in the paper (docs/scenarios.md, "LED presets").
    led.intensity_cd = 30.0;
    led.emitter_diameter_mm = 8.0;
    led.profile = {render::RadialRing{0.4, 4.0}, render::RadialRing{1.0, 1.0}};
  } else {
    // Standard 5 mm LED: 300 mcd, uniform dome. Calibrated on the emulated range sweep: at
    // 1 kbit/s it fades between 12 and 18 m, as the paper's normal LED past ~15 m.
    led.intensity_cd = 0.3;
    led.emitter_diameter_mm = 5.0;
    led.profile = {render::RadialRing{1.0, 1.0}};
  }
  return led;
}

void validate(const LedConfig& led) {
  require(std::isfinite(led.intensity_cd) && led.intensity_cd > 0.0 && led.intensity_cd <= 1e7, "intensity_cd",
          "must be in (0, 1e7] cd");
  require(std::isfinite(led.emitter_diameter_mm) && led.emitter_diameter_mm > 0.0 && led.emitter_diameter_mm <= 2000.0,
          "emitter_diameter_mm", "must be in (0, 2000] mm");
  require(!led.profile.empty() && led.profile.size() <= 8, "profile", "needs 1 to 8 rings");
  double prev = 0.0;
  double total = 0.0;
  for (const render::RadialRing& r : led.profile) {
    require(r.radius_fraction > prev && r.radius_fraction <= 1.0, "profile",
            "ring radii must increase within (0, 1] (fraction of the emitter radius)");
    require(r.relative_radiance >= 0.0 && std::isfinite(r.relative_radiance), "profile",
            "relative radiance must be >= 0");
    total += r.relative_radiance;
    prev = r.radius_fraction;
  }
  require(std::abs(prev - 1.0) < 1e-9, "profile", "the last ring must end at radius fraction 1");
  require(total > 0.0, "profile", "needs a ring with radiance > 0");
  require(led.tilt_deg >= 0.0 && led.tilt_deg <= 89.0, "tilt_deg", "must be in [0, 89] deg");
  require(std::isfinite(led.tilt_axis_deg), "tilt_axis_deg", "must be finite (deg)");
}

void validate(const MotionConfig& motion) {
  const auto range = [](double r) {
    require(std::isfinite(r) && r >= 0.05 && r <= 1e5, "range_m", "must be in [0.05, 1e5] m");
  };
  if (const auto* s = std::get_if<StaticMotionConfig>(&motion)) {
    require(finite2(s->position_px), "position_px", "must be finite (px)");
    range(s->range_m);
    if (s->position_m) require(finite3(*s->position_m), "position_m", "must be finite (m)");
  } else if (const auto* l = std::get_if<LinearMotionConfig>(&motion)) {
    require(finite2(l->start_px), "start_px", "must be finite (px)");
    require(finite2(l->velocity_px_s) && l->velocity_px_s.norm() <= 1e6, "velocity_px_s",
            "must be finite, |v| <= 1e6 px/s");
    range(l->range_m);
    require(l->start_m.has_value() == l->velocity_m_s.has_value(), l->start_m ? "velocity_m_s" : "start_m",
            "start_m and velocity_m_s go together (m, m/s)");
    if (l->start_m) require(finite3(*l->start_m), "start_m", "must be finite (m)");
    if (l->velocity_m_s) require(finite3(*l->velocity_m_s), "velocity_m_s", "must be finite (m/s)");
  } else if (const auto* c = std::get_if<CircularMotionConfig>(&motion)) {
    require(finite2(c->centre_px), "centre_px", "must be finite (px)");
    require(c->diameter_px > 0.0 && c->diameter_px <= 1e5, "diameter_px", "must be in (0, 1e5] px");
    require(c->speed_px_s >= 0.0 && c->speed_px_s <= 1e6, "speed_px_s", "must be in [0, 1e6] px/s");
    range(c->range_m);
    require(std::isfinite(c->phase_deg), "phase_deg", "must be finite (deg)");
  } else if (const auto* d = std::get_if<DroneMotionConfig>(&motion)) {
    require(finite2(d->centre_px), "centre_px", "must be finite (px)");
    range(d->range_m);
    require(d->extent_m.minCoeff() > 0.0 && finite3(d->extent_m), "extent_m", "components must be > 0 m");
    require(d->extent_m.z() < d->range_m, "extent_m", "depth extent must be smaller than range_m (m)");
    require(d->max_speed_m_s > 0.0 && d->max_speed_m_s <= 1000.0, "max_speed_m_s", "must be in (0, 1000] m/s");
    require(d->max_accel_m_s2 > 0.0 && d->max_accel_m_s2 <= 1e4, "max_accel_m_s2", "must be in (0, 1e4] m/s²");
    require(d->turn_time_s >= 0.01 && d->turn_time_s <= 100.0, "turn_time_s", "must be in [0.01, 100] s");
  } else if (const auto* h = std::get_if<HandheldMotionConfig>(&motion)) {
    require(finite2(h->centre_px), "centre_px", "must be finite (px)");
    range(h->range_m);
    require(h->amplitude_px > 0.0 && h->amplitude_px <= 1e4, "amplitude_px", "must be in (0, 1e4] px");
    require(h->max_speed_px_s > 0.0 && h->max_speed_px_s <= 1e6, "max_speed_px_s", "must be in (0, 1e6] px/s");
    require(h->max_accel_px_s2 > 0.0 && h->max_accel_px_s2 <= 1e8, "max_accel_px_s2", "must be in (0, 1e8] px/s²");
    require(h->jerk_rate_hz > 0.0 && h->jerk_rate_hz <= 1000.0, "jerk_rate_hz", "must be in (0, 1000] Hz");
  }
}

void validate(const TransmitterConfig& tx) {
  require(std::isfinite(tx.bit_rate_hz) && tx.bit_rate_hz >= 1.0 && tx.bit_rate_hz <= 1e6, "bit_rate_hz",
          "must be in [1, 1e6] Hz");
  const double period_us = 1e6 / tx.bit_rate_hz;
  require(tx.rise_time_us >= 0.0 && tx.rise_time_us <= period_us, "rise_time_us",
          "must be in [0, one bit period = " + std::to_string(period_us) + "] µs");
  require(tx.fall_time_us >= 0.0 && tx.fall_time_us <= period_us, "fall_time_us",
          "must be in [0, one bit period = " + std::to_string(period_us) + "] µs");
  require(!tx.message.empty(), "message", "must not be empty");
  for (const char ch : tx.message) {
    require(tx.framing != FrameFormat::kUart7E2MsbFirst || static_cast<unsigned char>(ch) < 128, "message",
            "uart_7e2_msb carries 7-bit ASCII only");
  }
  require(tx.repeats >= 0 && tx.repeats <= 1'000'000, "repeats", "must be in [0, 1e6] (0 = until the end)");
  require(tx.idle_level == 0 || tx.idle_level == 1, "idle_level", "must be 0 or 1");
  if (tx.lead_in_us) require(*tx.lead_in_us >= 0.0 && *tx.lead_in_us <= 1e10, "lead_in_us", "must be in [0, 1e10] µs");
  if (tx.idle_gap_us) {
    require(*tx.idle_gap_us >= 0.0 && *tx.idle_gap_us <= 1e10, "idle_gap_us", "must be in [0, 1e10] µs");
  }
  require(std::isfinite(tx.scintillation_sigma) && tx.scintillation_sigma >= 0.0 && tx.scintillation_sigma <= 2.0,
          "scintillation_sigma", "must be in [0, 2] (log units)");
  require(std::isfinite(tx.scintillation_hz) && tx.scintillation_hz > 0.0 && tx.scintillation_hz <= 1e5,
          "scintillation_hz", "must be in (0, 1e5] Hz");
}

void validate(const CameraConfig& camera) {
  render::validate(camera.intrinsics);
  require(finite3(camera.position_m), "position_m", "must be finite (m)");
  require(finite3(camera.rotation_deg), "rotation_deg", "must be finite (deg)");
  require(finite3(camera.rotation_rate_deg_s) && camera.rotation_rate_deg_s.norm() <= 36000.0, "ego_motion.rotation_rate_deg_s",
          "must be finite, |ω| <= 36000 deg/s");
  require(finite3(camera.velocity_m_s) && camera.velocity_m_s.norm() <= 1000.0, "ego_motion.velocity_m_s",
          "must be finite, |v| <= 1000 m/s");
}

void validate(const BackgroundConfig& bg) {
  require(bg.illuminance_lux >= 0.0 && bg.illuminance_lux <= 2e5, "illuminance_lux", "must be in [0, 2e5] lux");
  require(bg.daylight_lux >= 0.0 && bg.daylight_lux <= 2e5, "daylight_lux", "must be in [0, 2e5] lux");
  require(bg.illuminance_lux + bg.daylight_lux > 0.0, "illuminance_lux",
          "background needs some light: illuminance_lux + daylight_lux > 0 lux");
  require(bg.reflectance > 0.0 && bg.reflectance <= 1.0, "reflectance", "must be in (0, 1]");
  if (bg.texture) {
    require(bg.texture->distance_m >= 0.1 && bg.texture->distance_m <= 1e5, "texture.distance_m",
            "must be in [0.1, 1e5] m");
    require(bg.texture->width_m > 0.0 && bg.texture->width_m <= 1e6, "texture.width_m", "must be in (0, 1e6] m");
    require(bg.texture->gain > 0.0 && bg.texture->gain <= 10.0, "texture.gain", "must be in (0, 10]");
  }
  for (const DistractorConfig& d : bg.distractors) {
    require(d.position_px.allFinite(), "position_px", "must be finite (px)");
    require(d.range_m >= 0.05 && d.range_m <= 1e5, "range_m", "must be in [0.05, 1e5] m");
    require(d.intensity_cd > 0.0 && d.intensity_cd <= 1e8, "intensity_cd", "must be in (0, 1e8] cd");
    require(d.diameter_mm > 0.0 && d.diameter_mm <= 1e4, "diameter_mm", "must be in (0, 1e4] mm");
    require(d.flicker_hz >= 0.0 && d.flicker_hz <= 1e5, "flicker_hz", "must be in [0, 1e5] Hz (0 = steady)");
    require(d.flicker_depth >= 0.0 && d.flicker_depth <= 1.0, "flicker_depth", "must be in [0, 1]");
  }
}

void validate(const Scenario& s) {
  require(s.schema == kSchemaVersion, "schema", "unsupported schema version (this build reads schema 1)");
  require(s.duration_us > 0 && s.duration_us <= 3'600'000'000LL, "duration_us", "must be in (0, 3.6e9] µs");
  validate(s.camera);
  require(!s.transmitters.empty() && s.transmitters.size() <= 64, "transmitters", "needs 1 to 64 transmitters");
  for (const TransmitterConfig& t : s.transmitters) {
    validate(t);
    validate(t.led);
    validate(t.motion);
  }
  validate(s.background);
  require(s.truth.interval_us > 0.0 && s.truth.interval_us <= 100.0, "truth.interval_us", "must be in (0, 100] µs");
  require(s.render.supersample >= 1 && s.render.supersample <= 16, "render.supersample",
          "must be in [1, 16] (samples per pixel side)");
  require(s.render.max_aperture_samples >= 2 && s.render.max_aperture_samples <= 4096, "render.max_aperture_samples",
          "must be in [2, 4096] (lens samples)");
}

const char* framing_name(FrameFormat f) noexcept {
  return f == FrameFormat::kUart8N1LsbFirst ? "uart_8n1_lsb" : "uart_7e2_msb";
}

const char* led_type_name(LedType t) noexcept {
  switch (t) {
    case LedType::kBright: return "bright";
    case LedType::kCustom: return "custom";
    case LedType::kNormal: break;
  }
  return "normal";
}

const char* motion_type_name(const MotionConfig& m) noexcept {
  constexpr const char* kNames[] = {"static", "linear", "circular", "drone", "handheld"};
  return kNames[m.index()];
}

}  // namespace evlink::sim
