// Presets and validation of EmulatorConfig. The source of every preset value is given beside it;
// "placeholder" marks values no public source pins down for the IMX636 (they are the knobs the
// calibration against real beacon recordings sets: see docs/emulator.md, "Calibration").
#include "evlink/sim/emulator/config.hpp"

#include <cmath>
#include <string>

#include "evlink/core/error.hpp"

namespace evlink::sim::emulator {

EmulatorConfig EmulatorConfig::evk4() {
  EmulatorConfig c;
  PixelConfig& p = c.pixel;
  // Photoreceptor: IEBCS's characterised example uses ln(I + 1) and τ = 40 µs at 1 klux, i.e.
  // f_c = 4 kHz · (I + 1) / 1000 (IEBCS examples/00_video_2_events/1_example_video_to_events.py).
  p.dark_lux = 1.0;
  p.lowpass = true;
  p.cutoff_ref_hz = 4000.0;
  p.cutoff_ref_lux = 1000.0;
  // Low-light floor, calibrated on the Wang et al. 2022 beacon recordings (docs/sim-to-real.md):
  // their pixels respond alike to ON and OFF edges with a ~0.8 ms time constant, which is this
  // floor (τ = 1/(2π·200 Hz)). It is the order of v2e's photoreceptor law f_3dB·(I + 20)/275
  // (v2ecore/emulator_utils.py), which keeps 7.3 % of the bright-end cutoff at zero light (290 Hz
  // of 4 kHz). The linear law alone gives ~10 Hz on an indoor background (2 lux), a 16 ms OFF
  // relaxation: a static or slow LED blinking at kHz rates then fires almost nothing after its
  // first edge, whereas Wang et al. decoded static LEDs indoors up to 4 kbit/s, and the IMX636's
  // quoted low-light latency is < 1 ms at 5 lux (research/simulators.md §c). docs/emulator.md,
  // "Low-light bandwidth".
  p.cutoff_min_hz = 200.0;
  // placeholder: lets a bright 10 kHz OOK through (">10 000 fps" spec); the recordings above
  // never reach it (their pixels stay under the 50 lux knee of the floor).
  p.cutoff_max_hz = 12000.0;
  // Thresholds: the research note's recommended span θ ≈ 0.1–0.4 (simulators.md §c); OFF a little
  // above ON so that ON:OFF ≈ 1.1, as in the Wang et al. 2022 beacon recordings (1.13).
  p.threshold_on = 0.20;
  p.threshold_off = 0.22;
  p.threshold_sigma = 0.02;     // Prophesee's GPU simulator default σ = 0.022 (openeb core_ml gpu_simulator.py)
  p.threshold_min = 0.01;       // v2e clamp
  p.refractory_us = 10.0;       // Prophesee's GPU simulator default refractory period, 10 µs
  p.latency_us = 20.0;          // placeholder: readout latency beyond the photoreceptor (IEBCS example 100 µs includes more)
  p.jitter_us = 5.0;            // placeholder (IEBCS example: 10 µs)
  p.leak_rate_hz = 0.1;         // IEBCS: ≈0.1 Hz ON background at 161 lux and 3 klux; v2e noisy leak 0.1 Hz
  p.leak_spread_decades = 0.1;  // v2e noise_rate_cov_decades
  p.shot_rate_dark_hz = 6.0;    // IEBCS measured distributions: median 5–8 Hz per pixel at 0.1 lux
  p.shot_rate_bright_hz = 0.02; // IEBCS: OFF background almost absent at 161 lux
  p.shot_knee_lux = 1.0;        // placeholder: halfway point of the fall with irradiance
  p.shot_spread_decades = 0.1;  // as leak
  p.shot_on_fraction = 0.5;
  p.hot_pixel_fraction = 2e-5;  // placeholder: ≈18 hot pixels on the array
  p.hot_pixel_rate_hz = 20.0;   // placeholder
  // ERC off by default (EVK4 ships with it off; the rate is set by the user).
  c.sensor.erc_max_rate_eps = 0.0;
  return c;
}

EmulatorConfig EmulatorConfig::clean() {
  EmulatorConfig c = evk4();
  PixelConfig& p = c.pixel;
  p.lowpass = false;  // v2e clean: cutoff_hz = 0 disables the filter
  p.threshold_on = 0.2;
  p.threshold_off = 0.2;
  p.threshold_sigma = 0.0;
  p.refractory_us = 0.0;
  p.latency_us = 0.0;
  p.jitter_us = 0.0;
  p.leak_rate_hz = 0.0;
  p.shot_rate_dark_hz = 0.0;
  p.shot_rate_bright_hz = 0.0;
  p.hot_pixel_fraction = 0.0;
  return c;
}

EmulatorConfig EmulatorConfig::noisy() {
  EmulatorConfig c = evk4();
  PixelConfig& p = c.pixel;
  // v2e --dvs_params noisy: θ 0.2/0.2, σ 0.05, leak 0.1 Hz, shot 5 Hz, cov 0.1 decades.
  p.threshold_on = 0.2;
  p.threshold_off = 0.2;
  p.threshold_sigma = 0.05;
  p.leak_rate_hz = 0.1;
  p.leak_spread_decades = 0.1;
  p.shot_rate_dark_hz = 5.0;
  p.shot_rate_bright_hz = 1.25;  // v2e SHOT_NOISE_INTEN_FACTOR 0.25 from dark to white
  p.shot_knee_lux = 20.0;        // v2e's 20 DN lin-log knee, read as lux
  p.cutoff_ref_hz = 1000.0;      // slower photoreceptor (lower fo bias)
  p.hot_pixel_fraction = 1e-4;
  p.hot_pixel_rate_hz = 100.0;
  p.refractory_us = 50.0;        // IEBCS older README: refractory 50 µs, latency 200 µs, jitter 50 µs
  p.latency_us = 200.0;
  p.jitter_us = 50.0;
  return c;
}

EmulatorConfig EmulatorConfig::preset(std::string_view name) {
  if (name == "evk4") return evk4();
  if (name == "clean") return clean();
  if (name == "noisy") return noisy();
  throw ConfigError("preset", "unknown emulator preset '" + std::string(name) + "' (evk4, clean, noisy)");
}

namespace {
void positive(double v, const char* field, const char* unit) {
  require(std::isfinite(v) && v > 0.0, field, std::string("must be finite and > 0 (") + unit + ")");
}
void non_negative(double v, const char* field, const char* unit) {
  require(std::isfinite(v) && v >= 0.0, field, std::string("must be finite and ≥ 0 (") + unit + ")");
}
void unit_interval(double v, const char* field) {
  require(std::isfinite(v) && v >= 0.0 && v <= 1.0, field, "must lie in [0, 1] (fraction)");
}
}  // namespace

void validate(const EmulatorConfig& c) {
  const PixelConfig& p = c.pixel;
  positive(p.dark_lux, "pixel.dark_lux", "lux");
  positive(p.cutoff_ref_hz, "pixel.cutoff_ref_hz", "Hz");
  positive(p.cutoff_ref_lux, "pixel.cutoff_ref_lux", "lux");
  positive(p.cutoff_min_hz, "pixel.cutoff_min_hz", "Hz");
  positive(p.cutoff_max_hz, "pixel.cutoff_max_hz", "Hz");
  require(p.cutoff_min_hz <= p.cutoff_max_hz, "pixel.cutoff_min_hz", "must be ≤ cutoff_max_hz (Hz)");
  positive(p.threshold_on, "pixel.threshold_on", "log units");
  positive(p.threshold_off, "pixel.threshold_off", "log units");
  non_negative(p.threshold_sigma, "pixel.threshold_sigma", "log units");
  positive(p.threshold_min, "pixel.threshold_min", "log units");
  non_negative(p.refractory_us, "pixel.refractory_us", "µs");
  non_negative(p.latency_us, "pixel.latency_us", "µs");
  non_negative(p.jitter_us, "pixel.jitter_us", "µs");
  non_negative(p.leak_rate_hz, "pixel.leak_rate_hz", "Hz");
  require(std::isfinite(p.leak_spread_decades) && p.leak_spread_decades >= 0.0 && p.leak_spread_decades <= 3.0,
          "pixel.leak_spread_decades", "must lie in [0, 3] (decades)");
  non_negative(p.shot_rate_dark_hz, "pixel.shot_rate_dark_hz", "Hz");
  non_negative(p.shot_rate_bright_hz, "pixel.shot_rate_bright_hz", "Hz");
  require(p.shot_rate_bright_hz <= p.shot_rate_dark_hz, "pixel.shot_rate_bright_hz",
          "must be ≤ shot_rate_dark_hz: the shot rate falls with irradiance (Hz)");
  positive(p.shot_knee_lux, "pixel.shot_knee_lux", "lux");
  require(std::isfinite(p.shot_spread_decades) && p.shot_spread_decades >= 0.0 && p.shot_spread_decades <= 3.0,
          "pixel.shot_spread_decades", "must lie in [0, 3] (decades)");
  unit_interval(p.shot_on_fraction, "pixel.shot_on_fraction");
  unit_interval(p.hot_pixel_fraction, "pixel.hot_pixel_fraction");
  non_negative(p.hot_pixel_rate_hz, "pixel.hot_pixel_rate_hz", "Hz");
  non_negative(c.sensor.erc_max_rate_eps, "sensor.erc_max_rate_eps", "events/s");
  require(c.window_us > 0 && c.window_us <= 10'000'000, "window_us", "must lie in [1, 10^7] (µs)");
  if (c.sensor.erc_max_rate_eps > 0.0) {
    require(c.sensor.erc_period_us > 0 && c.window_us % c.sensor.erc_period_us == 0, "sensor.erc_period_us",
            "must be > 0 and divide window_us (µs)");
  }
  positive(c.max_motion_px, "max_motion_px", "px");
  positive(c.max_log_step, "max_log_step", "log units");
  require(c.max_pieces >= 1 && c.max_pieces <= 4096, "max_pieces", "must lie in [1, 4096] (pieces per step)");
  require(std::isfinite(c.max_ramp_relaxation) && c.max_ramp_relaxation >= 0.0 && c.max_ramp_relaxation <= 1.0,
          "max_ramp_relaxation", "must lie in [0, 1] (k_max × ramp duration)");
  positive(c.keyframe_max_motion_px, "keyframe_max_motion_px", "px");
  require(std::isfinite(c.keyframe_min_us) && c.keyframe_min_us >= 1.0, "keyframe_min_us",
          "must be finite and >= 1 (µs)");
}

}  // namespace evlink::sim::emulator
