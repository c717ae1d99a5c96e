// Moving background: key frames for B, exact transmitters (keyframe_emulator.hpp).
#include "evlink/sim/emulator/keyframe_emulator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "evlink/core/error.hpp"
#include "evlink/sim/emulator/random.hpp"
#include "evlink/sim/emulator/sparse_emulator.hpp"

namespace evlink::sim::emulator {

namespace {

const EmulatorConfig& validated(const EmulatorConfig& c) {
  validate(c);
  return c;
}

Geometry checked(const IrradianceSource& source) {
  const Geometry g = source.geometry();
  require(g.known(), "source.geometry", "width and height must be > 0 (px)");
  return g;
}

std::vector<float> background_at(const IrradianceSource& source, Geometry g, double t_us) {
  std::vector<float> b(static_cast<std::size_t>(g.width) * g.height, 0.0F);
  source.background_at(t_us, b);
  for (const float v : b) require(std::isfinite(v) && v >= 0.0F, "source.background", "must be finite and >= 0 (lux)");
  return b;
}

// Key intervals per window: the smallest n with speed · window/n ≤ max motion, kept ≥ the
// minimum spacing.
int keys_per_window(const EmulatorConfig& c, double speed_px_s) {
  const auto w = static_cast<double>(c.window_us);
  if (!(speed_px_s > 0.0)) return 1;
  const double spacing_us = c.keyframe_max_motion_px / speed_px_s * 1e6;
  const double n = std::ceil(w / spacing_us);
  const double n_max = std::max(1.0, std::floor(w / c.keyframe_min_us));
  return static_cast<int>(std::clamp(n, 1.0, n_max));
}

}  // namespace

KeyframeEmulator::KeyframeEmulator(const EmulatorConfig& config, const IrradianceSource& source)
    : config_(validated(config)),
      source_(source),
      geometry_(checked(source)),
      tx_count_(source.transmitter_count()),
      bg_a_(background_at(source, geometry_, 0.0)),
      bg_b_(bg_a_.size(), 0.0F),
      model_(config_, geometry_),
      noise_(config_.pixel, geometry_, bg_a_),
      output_(config_.sensor, config_.window_us),
      per_window_(keys_per_window(config_, source.background_speed_px_s())) {
  states_.resize(bg_a_.size());
  for (std::uint32_t i = 0; i < states_.size(); ++i) model_.init(states_[i], i, static_cast<double>(bg_a_[i]), 0.0);
  lit_mark_.assign(bg_a_.size(), 0);
  noise_.tabulate_rates();  // a trial per pixel and key interval
  log_a_.resize(bg_a_.size());
  for (std::size_t i = 0; i < bg_a_.size(); ++i) log_a_[i] = model_.log_intensity(static_cast<double>(bg_a_[i]));
}

const PixelState& KeyframeEmulator::pixel(std::uint16_t x, std::uint16_t y) const {
  if (!geometry_.contains(x, y)) throw std::out_of_range("KeyframeEmulator::pixel: outside the array");
  return states_[static_cast<std::size_t>(y) * geometry_.width + x];
}

void KeyframeEmulator::generate(TimeUs t_end_us, const EventSink& sink) {
  require(t_end_us >= now_ && t_end_us % config_.window_us == 0, "t_end_us",
          "must be >= now() and a multiple of window_us (µs)");
  const auto w = static_cast<double>(config_.window_us);
  while (now_ < t_end_us) {
    const auto w0 = static_cast<double>(now_);
    for (int k = 0; k < per_window_; ++k) {
      const double ta = w0 + w * k / per_window_;
      const double tb = k + 1 == per_window_ ? w0 + w : w0 + w * (k + 1) / per_window_;
      key_interval(ta, tb);
    }
    // Every pixel has been advanced to the window's end: its events are all known (latency only
    // delays stamps; later ones wait in the output stage).
    output_.flush(now_, now_ + config_.window_us, sink, stats_);
    now_ += config_.window_us;
  }
}

void KeyframeEmulator::key_interval(double ta, double tb) {
  source_.background_at(tb, bg_b_);
  ++key_;
  const double span = tb - ta;
  const double inv_span = 1.0 / span;

  // Nodes: the key frames, every breakpoint inside, and enough intermediate samples that no
  // transmitter moves more than max_motion_px between two (its displacement over the interval,
  // spread evenly; the key intervals are short against any change of speed).
  nodes_.clear();
  nodes_.push_back(ta);
  nodes_.push_back(tb);
  source_.breakpoints(ta, tb, nodes_);
  for (std::size_t j = 0; j < tx_count_; ++j) {
    const TransmitterSample a = source_.transmitter(j, ta, Side::kAfter);
    const TransmitterSample b = source_.transmitter(j, tb, Side::kBefore);
    const double moved = std::hypot(b.x_px - a.x_px, b.y_px - a.y_px);
    // (capped: a transmitter that jumps, e.g. into view, needs no samples along the jump)
    const auto extra = static_cast<int>(std::min(std::ceil(moved / config_.max_motion_px), 4096.0)) - 1;
    for (int i = 1; i <= extra; ++i) nodes_.push_back(ta + span * i / (extra + 1));
  }
  std::sort(nodes_.begin(), nodes_.end());
  nodes_.erase(std::unique(nodes_.begin(), nodes_.end()), nodes_.end());
  const std::size_t pieces = nodes_.size() - 1;

  // Transmitter samples at both ends of every node interval (one-sided at breakpoints), and the
  // pixels they touch.
  start_.resize(pieces * tx_count_);
  end_.resize(pieces * tx_count_);
  lit_.clear();
  const int width = geometry_.width;
  const int height = geometry_.height;
  for (std::size_t p = 0; p < pieces; ++p) {
    for (std::size_t j = 0; j < tx_count_; ++j) {
      TransmitterSample& a = start_[p * tx_count_ + j];
      TransmitterSample& b = end_[p * tx_count_ + j];
      a = source_.transmitter(j, nodes_[p], Side::kAfter);
      b = source_.transmitter(j, nodes_[p + 1], Side::kBefore);
      if (!(a.modulation > 0.0) && !(b.modulation > 0.0)) continue;
      for (const TransmitterSample* s : {&a, &b}) {
        const double r = s->radius_px();
        const int x0 = std::max(0, static_cast<int>(std::floor(s->x_px - r)));
        const int x1 = std::min(width - 1, static_cast<int>(std::ceil(s->x_px + r)));
        const int y0 = std::max(0, static_cast<int>(std::floor(s->y_px - r)));
        const int y1 = std::min(height - 1, static_cast<int>(std::ceil(s->y_px + r)));
        for (int y = y0; y <= y1; ++y) {
          for (int x = x0; x <= x1; ++x) {
            const auto idx = static_cast<std::uint32_t>(y * width + x);
            if (lit_mark_[idx] == key_) continue;
            lit_mark_[idx] = key_;
            lit_.push_back(idx);
          }
        }
      }
    }
  }

  RawEventBuffer& out = output_.buffer();
  // One pixel over [ta, tb]: through the node intervals when lit, in one linear step otherwise,
  // with its noise trial inside the piece that holds its instant.
  const auto run_pixel = [&](std::uint32_t index, bool lit) {
    PixelState& s = states_[index];
    const double b0 = static_cast<double>(bg_a_[index]);
    const double b1 = static_cast<double>(bg_b_[index]);
    const NoiseField::FrameTrial noise =
        noise_.frame_trial(index, b0, ta, tb, PixelModel::kStreamKeyframeNoise, key_);
    const double px = static_cast<double>(index % static_cast<std::uint32_t>(width));
    const double py = static_cast<double>(index / static_cast<std::uint32_t>(width));
    const auto light = [&](double t, std::size_t p, bool at_end) {
      double i = b0 + (b1 - b0) * (t - ta) * inv_span;
      if (lit) {
        const std::vector<TransmitterSample>& samples = at_end ? end_ : start_;
        for (std::size_t j = 0; j < tx_count_; ++j) i += samples[p * tx_count_ + j].irradiance_at(px, py);
      }
      return std::max(i, 0.0);
    };
    if (!lit && !noise.hit) {
      // The common case: one linear step, reusing ln(B + I_dark) of the previous key frame.
      const double u1 = model_.log_intensity(b1);
      model_.step_with_log(s, index, tb, b0, b1, log_a_[index], u1, out);
      log_a_[index] = u1;
      ++stats_.steps;
      return;
    }
    log_a_[index] = model_.log_intensity(b1);
    const std::size_t n_pieces = lit ? pieces : 1;
    for (std::size_t p = 0; p < n_pieces; ++p) {
      const double t0 = lit ? nodes_[p] : ta;
      const double t1 = lit ? nodes_[p + 1] : tb;
      // (the noise event, if any, goes in the piece that holds its instant)
      step_with_trial(model_, s, index, t1, light(t0, p, false), light(t1, p, true), noise, out, stats_.noise_blind);
      ++stats_.steps;
    }
  };
  for (std::uint32_t index = 0; index < states_.size(); ++index) {
    if (lit_mark_[index] != key_) run_pixel(index, false);
  }
  for (const std::uint32_t index : lit_) run_pixel(index, true);
  bg_a_.swap(bg_b_);
}

std::unique_ptr<EventEmulator> make_emulator(const EmulatorConfig& config, const IrradianceSource& source) {
  if (source.background_dynamic()) return std::make_unique<KeyframeEmulator>(config, source);
  return std::make_unique<SparseEmulator>(config, source);
}

}  // namespace evlink::sim::emulator
