// Per-pixel noise rates and alias sampling over the array (model and sources in noise_field.hpp).
#include "evlink/sim/emulator/noise_field.hpp"

#include <algorithm>
#include <cmath>

#include "evlink/core/error.hpp"

namespace evlink::sim::emulator {

double shot_rate_hz(const PixelConfig& c, double lux) noexcept {
  const double knee = c.shot_knee_lux;
  return c.shot_rate_bright_hz + (c.shot_rate_dark_hz - c.shot_rate_bright_hz) * knee / (std::max(lux, 0.0) + knee);
}

NoiseField::NoiseField(const PixelConfig& config, Geometry geometry, std::span<const float> background)
    : config_(config), geometry_(geometry), background_(background) {
  const std::size_t n = static_cast<std::size_t>(geometry.width) * geometry.height;
  require(background.size() == n, "background", "must hold width × height irradiances (lux)");
  std::vector<double> rates(n);
  for (int kind = 0; kind < 2; ++kind) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto k = static_cast<std::uint32_t>(i);
      rates[i] = kind == 0 ? leak_rate_hz(k) : shot_rate_hz(k, static_cast<double>(background_[i]));
    }
    kind_hz_[kind] = build_alias(rates, tables_[kind]);
    total_hz_ += kind_hz_[kind];
  }
  // Hot pixels all fire at hot_pixel_rate_hz: a uniform pick among them, no table over the array.
  for (std::uint32_t i = 0; i < n; ++i) {
    if (hot_rate_hz(i) > 0.0) hot_pixels_.push_back(i);
  }
  kind_hz_[2] = static_cast<double>(hot_pixels_.size()) * config_.hot_pixel_rate_hz;
  total_hz_ += kind_hz_[2];
}

double NoiseField::build_alias(std::vector<double>& rates, PixelArray<AliasCell>& table) {
  double total = 0.0;
  for (double r : rates) total += r;
  table.clear();
  if (total <= 0.0) return 0.0;
  // Vose's alias method: O(n) construction, O(1) sampling.
  const std::size_t n = rates.size();
  table.assign(n, AliasCell{1.0F, 0});
  std::vector<std::uint32_t> small;
  std::vector<std::uint32_t> large;
  const double scale = static_cast<double>(n) / total;
  for (std::size_t i = 0; i < n; ++i) {
    rates[i] *= scale;
    table[i].alias = static_cast<std::uint32_t>(i);
    (rates[i] < 1.0 ? small : large).push_back(static_cast<std::uint32_t>(i));
  }
  while (!small.empty() && !large.empty()) {
    const std::uint32_t s = small.back();
    small.pop_back();
    const std::uint32_t l = large.back();
    table[s] = AliasCell{static_cast<float>(rates[s]), l};
    rates[l] = (rates[l] + rates[s]) - 1.0;
    if (rates[l] < 1.0) {
      large.pop_back();
      small.push_back(l);
    }
  }
  // Leftovers (rounding) keep prob 1 and alias themselves.
  return total;
}

double NoiseField::leak_rate_hz(std::uint32_t index) const noexcept {
  if (config_.leak_rate_hz <= 0.0) return 0.0;
  const double n = hash_normal(config_.seed, PixelModel::kStreamLeak, index);
  return config_.leak_rate_hz * std::pow(10.0, config_.leak_spread_decades * n);
}

double NoiseField::shot_rate_hz(std::uint32_t index, double lux) const noexcept {
  const double mean = emulator::shot_rate_hz(config_, lux);
  if (mean <= 0.0) return 0.0;
  const double n = hash_normal(config_.seed, PixelModel::kStreamShot, index);
  return mean * std::pow(10.0, config_.shot_spread_decades * n);
}

NoiseField::FrameTrial NoiseField::frame_trial(std::uint32_t index, double lux, double t0_us, double t1_us,
                                               std::uint64_t stream, std::uint64_t draw) const noexcept {
  FrameTrial out;
  const bool table = !leak_hz_.empty();
  const double leak = table ? leak_hz_[index] : leak_rate_hz(index);
  const double shot = table ? emulator::shot_rate_hz(config_, lux) * shot_scale_[index] : shot_rate_hz(index, lux);
  const double rate = leak + shot + (table ? hot_hz_[index] : hot_rate_hz(index));
  const double p = std::min(1.0, rate * (t1_us - t0_us) * 1e-6);
  if (!(p > 0.0) || !(hash_uniform(config_.seed, stream, index, 4 * draw) < p)) return out;
  out.hit = true;
  out.t_us = t0_us + (t1_us - t0_us) * hash_uniform(config_.seed, stream, index, 4 * draw + 1);
  out.latency_bits = hash64(config_.seed, stream, index, 4 * draw + 3);
  const double pick = hash_uniform(config_.seed, stream, index, 4 * draw + 2);
  const double q = pick * rate;
  out.kind = EventKind::kHot;
  out.on = pick < 0.5;
  if (q < leak) {
    out.kind = EventKind::kLeak;
    out.on = true;
  } else if (q < leak + shot) {
    out.kind = EventKind::kShot;
    out.on = (q - leak) / shot < config_.shot_on_fraction;
  }
  return out;
}

void step_with_trial(const PixelModel& model, PixelState& s, std::uint32_t index, double t1, double i0, double i1,
                     const NoiseField::FrameTrial& trial, RawEventBuffer& out, std::uint64_t& noise_blind) {
  const double t0 = s.t;
  if (!trial.hit || trial.t_us < t0 || trial.t_us >= t1) {
    model.step(s, index, t1, i0, i1, out);
    return;
  }
  const double in = i0 + (i1 - i0) * (trial.t_us - t0) / (t1 - t0);
  model.step(s, index, trial.t_us, i0, in, out);
  if (!model.noise(s, index, trial.kind, trial.on, false, trial.latency_bits, out)) ++noise_blind;
  model.step(s, index, t1, in, i1, out);
}

void NoiseField::tabulate_rates() {
  const std::size_t n = static_cast<std::size_t>(geometry_.width) * geometry_.height;
  leak_hz_.resize(n);
  shot_scale_.resize(n);
  hot_hz_.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    leak_hz_[i] = leak_rate_hz(i);
    shot_scale_[i] = std::pow(10.0, config_.shot_spread_decades * hash_normal(config_.seed, PixelModel::kStreamShot, i));
    hot_hz_[i] = hot_rate_hz(i);
  }
}

double NoiseField::hot_rate_hz(std::uint32_t index) const noexcept {
  if (config_.hot_pixel_fraction <= 0.0 || config_.hot_pixel_rate_hz <= 0.0) return 0.0;
  return hash_uniform(config_.seed, PixelModel::kStreamHot, index) < config_.hot_pixel_fraction
             ? config_.hot_pixel_rate_hz
             : 0.0;
}

double NoiseField::rate_hz(std::uint32_t index) const noexcept {
  return leak_rate_hz(index) + shot_rate_hz(index, static_cast<double>(background_[index])) + hot_rate_hz(index);
}

}  // namespace evlink::sim::emulator
