// Shared helpers for the emulator tests: collecting output, analytic scenes, a reference ODE
// integrator independent of the emulator's closed form.
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <vector>

#include "evlink/sim/emulator/config.hpp"
#include "evlink/sim/emulator/output_stage.hpp"
#include "evlink/sim/emulator/pixel_model.hpp"
#include "evlink/sim/emulator/synthetic_source.hpp"

namespace evlink::sim::emulator::testing {

/// Everything an emulator delivered.
struct Collected {
  std::vector<Event> events;
  std::vector<EventKind> kinds;
  std::vector<OutputWindow> windows;  // spans cleared (only the bounds are kept)
};

inline EventSink collector(Collected& c) {
  return [&c](const OutputWindow& w) {
    c.events.insert(c.events.end(), w.events.begin(), w.events.end());
    c.kinds.insert(c.kinds.end(), w.kinds.begin(), w.kinds.end());
    c.windows.push_back(OutputWindow{w.t_begin, w.t_end, {}, {}});
  };
}

template <class Emulator>
Collected run(Emulator& emulator, TimeUs t_end) {
  Collected c;
  emulator.generate(t_end, collector(c));
  return c;
}

/// Events grouped by pixel index (y · width + x), each in time order.
inline std::map<std::uint32_t, std::vector<Event>> by_pixel(const std::vector<Event>& events, int width) {
  std::map<std::uint32_t, std::vector<Event>> m;
  for (const Event& e : events) m[static_cast<std::uint32_t>(e.y * width + e.x)].push_back(e);
  return m;
}

/// The pixel model without noise, latency, jitter or refractory period (but with the low-pass
/// and threshold mismatch): the setting in which events × θ reconstruct V exactly.
inline EmulatorConfig ideal_lowpass_config() {
  EmulatorConfig c = EmulatorConfig::evk4();
  PixelConfig& p = c.pixel;
  p.refractory_us = 0.0;
  p.latency_us = 0.0;
  p.jitter_us = 0.0;
  p.leak_rate_hz = 0.0;
  p.shot_rate_dark_hz = 0.0;
  p.shot_rate_bright_hz = 0.0;
  p.hot_pixel_fraction = 0.0;
  return c;
}

/// evk4 without noise (signal only).
inline EmulatorConfig quiet_evk4() {
  EmulatorConfig c = EmulatorConfig::evk4();
  c.pixel.leak_rate_hz = 0.0;
  c.pixel.shot_rate_dark_hz = 0.0;
  c.pixel.shot_rate_bright_hz = 0.0;
  c.pixel.hot_pixel_fraction = 0.0;
  return c;
}

inline SyntheticTransmitter gaussian_led(double x, double y, double peak_lux, double sigma_px) {
  SyntheticTransmitter t;
  t.footprint.peak_lux = peak_lux;
  t.footprint.sigma_major_px = sigma_px;
  t.footprint.sigma_minor_px = sigma_px;
  t.x0_px = x;
  t.y0_px = y;
  return t;
}

/// Reference photoreceptor output of pixel (x, y): classical RK4 on dV/dt = k(I)(ln(I+I_dark) − V)
/// with the true (not interpolated) irradiance, from V = u_bg at t = 0, sampled at the integer
/// times `times_us` (increasing). Each µs is cut into `substeps` RK4 steps; modulation edges
/// must fall on integer µs (a step ending on one uses the value before it).
inline std::vector<double> reference_v(const SyntheticSource& src, const PixelModel& model, int x, int y,
                                       const std::vector<TimeUs>& times_us, int substeps) {
  auto f = [&](double t, double v, Side side) {
    const double lux = src.irradiance(x, y, t, side);
    return model.rate(lux) * (model.log_intensity(lux) - v);
  };
  std::vector<double> out;
  double v = model.log_intensity(src.irradiance(x, y, 0.0));
  TimeUs now = 0;
  const double h = 1.0 / substeps;
  for (TimeUs target : times_us) {
    for (; now < target; ++now) {
      for (int i = 0; i < substeps; ++i) {
        const double t = static_cast<double>(now) + i * h;
        const Side end = (i + 1 == substeps) ? Side::kBefore : Side::kAfter;
        const double k1 = f(t, v, Side::kAfter);
        const double k2 = f(t + 0.5 * h, v + 0.5 * h * k1, Side::kAfter);
        const double k3 = f(t + 0.5 * h, v + 0.5 * h * k2, Side::kAfter);
        const double k4 = f(t + h, v + h * k3, end);
        v += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
      }
    }
    out.push_back(v);
  }
  return out;
}

}  // namespace evlink::sim::emulator::testing
