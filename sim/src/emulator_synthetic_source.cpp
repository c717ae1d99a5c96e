// Analytic irradiance sources (see synthetic_source.hpp).
#include "evlink/sim/emulator/synthetic_source.hpp"

#include <algorithm>
#include <cmath>

namespace evlink::sim::emulator {
namespace {

// Bit index of boundary nearest to t, and whether t sits on it (within rounding).
struct BitPosition {
  long long index;
  bool on_boundary;
};

BitPosition bit_position(double t_us, double start_us, double period_us) noexcept {
  const double r = (t_us - start_us) / period_us;
  const double nearest = std::round(r);
  if (std::abs(t_us - (start_us + nearest * period_us)) <= 1e-9 * std::max(1.0, std::abs(t_us))) {
    return {static_cast<long long>(nearest), true};
  }
  return {static_cast<long long>(std::floor(r)), false};
}

}  // namespace

double SyntheticTransmitter::modulation(double t_us, Side side) const noexcept {
  auto bit = [&](long long i) -> double {
    if (i < 0) return 0.0;
    if (bits.empty()) return 1.0;
    return bits[static_cast<std::size_t>(i % static_cast<long long>(bits.size()))] != 0 ? 1.0 : 0.0;
  };
  if (bits.empty()) {
    if (t_us == start_us) return side == Side::kAfter && rise_us <= 0.0 ? 1.0 : 0.0;
    if (t_us < start_us) return 0.0;
    if (rise_us > 0.0 && t_us < start_us + rise_us) return (t_us - start_us) / rise_us;
    return 1.0;
  }
  const BitPosition b = bit_position(t_us, start_us, bit_period_us);
  if (b.on_boundary) {
    if (rise_us > 0.0 || side == Side::kAfter) return (rise_us > 0.0) ? bit(b.index - 1) : bit(b.index);
    return bit(b.index - 1);
  }
  const long long i = b.index;
  const double into = t_us - (start_us + static_cast<double>(i) * bit_period_us);
  const double now = bit(i);
  const double before = bit(i - 1);
  if (rise_us > 0.0 && into < rise_us && now != before) return before + (now - before) * into / rise_us;
  return now;
}

void SyntheticTransmitter::position(double t_us, double& x, double& y) const noexcept {
  switch (motion) {
    case Motion::kStatic:
      x = x0_px;
      y = y0_px;
      return;
    case Motion::kLinear:
      x = x0_px + vx_px_per_s * t_us * 1e-6;
      y = y0_px + vy_px_per_s * t_us * 1e-6;
      return;
    case Motion::kCircle: {
      const double angle = phase_rad + (radius_px > 0.0 ? speed_px_per_s * t_us * 1e-6 / radius_px : 0.0);
      x = x0_px + radius_px * std::cos(angle);
      y = y0_px + radius_px * std::sin(angle);
      return;
    }
  }
}

void SyntheticSource::background(std::span<float> out) const {
  for (int y = 0; y < geometry_.height; ++y) {
    for (int x = 0; x < geometry_.width; ++x) {
      out[static_cast<std::size_t>(y) * geometry_.width + static_cast<std::size_t>(x)] =
          background_fn_ ? background_fn_(x, y) : static_cast<float>(background_lux_);
    }
  }
}

TransmitterSample SyntheticSource::transmitter(std::size_t i, double t_us, Side side) const {
  const SyntheticTransmitter& tx = transmitters_[i];
  TransmitterSample s;
  tx.position(t_us, s.x_px, s.y_px);
  s.modulation = tx.modulation(t_us, side);
  s.shape = TransmitterSample::Shape::kGaussian;
  s.gaussian = tx.footprint;
  return s;
}

void SyntheticSource::breakpoints(double t0_us, double t1_us, std::vector<double>& out) const {
  for (const SyntheticTransmitter& tx : transmitters_) {
    auto add = [&](double t) {
      if (t > t0_us && t < t1_us) out.push_back(t);
    };
    if (tx.bits.empty()) {
      add(tx.start_us);
      if (tx.rise_us > 0.0) add(tx.start_us + tx.rise_us);
      continue;
    }
    const double first = std::max(0.0, std::floor((t0_us - tx.rise_us - tx.start_us) / tx.bit_period_us));
    for (auto i = static_cast<long long>(first);; ++i) {
      const double tb = tx.start_us + static_cast<double>(i) * tx.bit_period_us;
      if (tb >= t1_us) break;
      const auto n = static_cast<long long>(tx.bits.size());
      const bool now = tx.bits[static_cast<std::size_t>(i % n)] != 0;
      const bool before = i > 0 && tx.bits[static_cast<std::size_t>((i - 1) % n)] != 0;
      if (now == before) continue;
      add(tb);
      if (tx.rise_us > 0.0) add(tb + tx.rise_us);
    }
  }
}

double SyntheticSource::irradiance(int x, int y, double t_us, Side side) const {
  double lux = background_fn_ ? static_cast<double>(background_fn_(x, y)) : background_lux_;
  for (std::size_t j = 0; j < transmitters_.size(); ++j) lux += transmitter(j, t_us, side).irradiance_at(x, y);
  return lux;
}

}  // namespace evlink::sim::emulator
