// Analytic irradiance sources for tests, benchmarks and quick experiments: Gaussian LEDs that are
// static, move in a straight line or on a circle, and blink with on-off keying (a repeating bit
// pattern, optional linear rise/fall), over a uniform or user-given static background.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "evlink/sim/emulator/irradiance_source.hpp"

namespace evlink::sim::emulator {

/// One analytic transmitter.
struct SyntheticTransmitter {
  enum class Motion : std::uint8_t { kStatic, kLinear, kCircle };
  GaussianFootprint footprint{};
  Motion motion = Motion::kStatic;
  double x0_px = 0.0;           ///< position at t = 0 (static, linear) or circle centre (px)
  double y0_px = 0.0;
  double vx_px_per_s = 0.0;     ///< linear motion velocity (px/s)
  double vy_px_per_s = 0.0;
  double radius_px = 0.0;       ///< circle radius (px)
  double speed_px_per_s = 0.0;  ///< speed along the circle (px/s), positive = towards +y first
  double phase_rad = 0.0;       ///< angle on the circle at t = 0 (rad)
  // Modulation: off before start_us; then bit i (repeating `bits`) holds during
  // [start_us + i·bit_period_us, start_us + (i+1)·bit_period_us). Empty bits = always on.
  std::vector<std::uint8_t> bits{};
  double bit_period_us = 100.0;
  double start_us = 0.0;
  double rise_us = 0.0;         ///< linear transition time at each change (µs, ≤ bit_period_us)

  /// m(t) with the one-sided value at a bit boundary.
  [[nodiscard]] double modulation(double t_us, Side side) const noexcept;
  /// Centre (px) at t.
  void position(double t_us, double& x, double& y) const noexcept;
};

/// A static background plus any number of SyntheticTransmitters.
class SyntheticSource final : public IrradianceSource {
 public:
  SyntheticSource(Geometry geometry, double background_lux) : geometry_(geometry), background_lux_(background_lux) {}

  /// Replaces the uniform background by bg(x, y) (lux).
  void set_background(std::function<float(int x, int y)> bg) { background_fn_ = std::move(bg); }
  void add(SyntheticTransmitter t) { transmitters_.push_back(std::move(t)); }
  [[nodiscard]] const SyntheticTransmitter& transmitter_spec(std::size_t i) const { return transmitters_.at(i); }

  [[nodiscard]] Geometry geometry() const override { return geometry_; }
  void background(std::span<float> out) const override;
  [[nodiscard]] std::size_t transmitter_count() const override { return transmitters_.size(); }
  [[nodiscard]] TransmitterSample transmitter(std::size_t i, double t_us, Side side) const override;
  void breakpoints(double t0_us, double t1_us, std::vector<double>& out) const override;

  /// Total irradiance at pixel (x, y) and time t (lux), for reference computations in tests.
  [[nodiscard]] double irradiance(int x, int y, double t_us, Side side = Side::kAfter) const;

 private:
  Geometry geometry_;
  double background_lux_;
  std::function<float(int, int)> background_fn_;
  std::vector<SyntheticTransmitter> transmitters_;
};

}  // namespace evlink::sim::emulator
