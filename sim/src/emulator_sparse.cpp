// Exact, sparse event emulator (algorithm in sparse_emulator.hpp, model in pixel_model.hpp).
#include "evlink/sim/emulator/sparse_emulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "evlink/core/error.hpp"

namespace evlink::sim::emulator {
namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr std::uint32_t kSerialLimit = 0xF0000000U;  // renumber before the 32-bit counters wrap
constexpr int kMaxStepsPerSegment = 100000;
constexpr std::int64_t kWheelSize = SparseEmulatorWheel::kSize;

bool heap_later(const auto& a, const auto& b) noexcept {
  if (a.t != b.t) return a.t > b.t;
  return a.index > b.index;
}

bool same_sample(const TransmitterSample& a, const TransmitterSample& b) noexcept {
  return a.x_px == b.x_px && a.y_px == b.y_px && a.modulation == b.modulation && a.shape == b.shape &&
         a.gaussian.peak_lux == b.gaussian.peak_lux && a.gaussian.sigma_major_px == b.gaussian.sigma_major_px &&
         a.gaussian.sigma_minor_px == b.gaussian.sigma_minor_px && a.gaussian.angle_rad == b.gaussian.angle_rad &&
         a.stencil.values.data() == b.stencil.values.data() && a.stencil.scale == b.stencil.scale;
}

Geometry checked_geometry(const IrradianceSource& source) {
  const Geometry g = source.geometry();
  require(g.known(), "source.geometry", "width and height must be > 0 (px)");
  return g;
}

std::vector<float> read_background(const IrradianceSource& source, Geometry g) {
  std::vector<float> bg(static_cast<std::size_t>(g.width) * g.height, 0.0F);
  source.background(bg);
  for (float& v : bg) {
    require(std::isfinite(v) && v >= 0.0F, "source.background", "irradiance must be finite and ≥ 0 (lux)");
  }
  return bg;
}

const EmulatorConfig& validated(const EmulatorConfig& c) {
  validate(c);
  return c;
}

}  // namespace

SparseEmulator::SparseEmulator(const EmulatorConfig& config, const IrradianceSource& source)
    : config_(validated(config)),
      source_(source),
      geometry_(checked_geometry(source)),
      tx_count_(source.transmitter_count()),
      background_(read_background(source, geometry_)),
      model_(config_, geometry_),
      noise_(config_.pixel, geometry_, background_),
      output_(config_.sensor, config_.window_us),
      rng_(mix64(config_.pixel.seed ^ 0x6e6f697365ULL)),
      ramp_rate_limit_(config_.pixel.lowpass ? 2.0 * 3.14159265358979323846e-6 * config_.pixel.cutoff_max_hz
                                             : std::numeric_limits<double>::infinity()) {
  states_.resize(background_.size());
  for (std::size_t i = 0; i < states_.size(); ++i) {
    model_.init(states_[i], static_cast<std::uint32_t>(i), static_cast<double>(background_[i]), 0.0);
  }
  const double rate_per_us = noise_.total_rate_hz() * 1e-6;
  next_noise_us_ = rate_per_us > 0.0 ? rng_.exponential() / rate_per_us : std::numeric_limits<double>::infinity();
}

const PixelState& SparseEmulator::pixel(std::uint16_t x, std::uint16_t y) const {
  if (!geometry_.contains(x, y)) throw std::out_of_range("SparseEmulator::pixel: outside the array");
  return states_[static_cast<std::size_t>(y) * geometry_.width + x];
}

std::uint32_t SparseEmulator::next_serial(std::uint32_t& counter) { return ++counter; }

void SparseEmulator::renumber_if_needed() {
  // Serial counters are 32-bit; before one could wrap (after ~10^9 grid points, a day of
  // simulated time), forget every serial stored in the pixels. Done between windows only.
  if (window_serial_ < kSerialLimit && grid_serial_ < kSerialLimit) return;
  for (PixelState& s : states_) {
    s.cache_serial = 0;
    s.drive_window = 0;
    s.noise_window = 0;
  }
  window_serial_ = 0;
  grid_serial_ = 0;
}

void SparseEmulator::generate(TimeUs t_end_us, const EventSink& sink) {
  require(t_end_us >= now_, "t_end_us", "must not be before now() (µs)");
  require(t_end_us % config_.window_us == 0, "t_end_us", "must be a multiple of window_us (µs)");
  while (now_ < t_end_us) {
    const TimeUs w1 = now_ + config_.window_us;
    run_window(now_, w1, sink);
    now_ = w1;
  }
}

void SparseEmulator::run_window(TimeUs w0_us, TimeUs w1_us, const EventSink& sink) {
  const auto w0 = static_cast<double>(w0_us);
  const auto w1 = static_cast<double>(w1_us);
  renumber_if_needed();
  next_serial(window_serial_);
  window_index_ = w0_us / config_.window_us;
  // Entries of the far future move into the wheel as their window comes within its horizon.
  const double horizon = static_cast<double>((window_index_ + kWheelSize) * config_.window_us);
  while (!overflow_.empty() && overflow_.front().t < horizon) {
    std::pop_heap(overflow_.begin(), overflow_.end(), [](const HeapEntry& a, const HeapEntry& b) { return heap_later(a, b); });
    const HeapEntry e = overflow_.back();
    overflow_.pop_back();
    const auto w = static_cast<std::int64_t>(std::floor(e.t / static_cast<double>(config_.window_us)));
    wheel_[static_cast<std::size_t>(std::max(w, window_index_) % kWheelSize)].push_back(e);
  }
  RawEventBuffer& out = output_.buffer();

  build_grid(w0, w1);
  draw_noise(w1);
  driven_.clear();
  drive_steps();
  // Driven pixels become free. Those still lit at the window end will almost surely be driven
  // again next window: their scheduling waits until that is known (saves a heap entry each).
  const std::uint32_t last_point = grid_.back().serial;
  for (std::uint32_t index : deferred_) {
    PixelState& s = states_[index];
    if (s.drive_window != window_serial_) schedule(index, s);
  }
  deferred_.clear();
  for (std::uint32_t index : driven_) {
    PixelState& s = states_[index];
    if (s.t == w1 && s.cache_serial == last_point && s.i_cache != s.bg_lux) {
      deferred_.push_back(index);
    } else {
      schedule(index, s);
    }
  }

  // Noise on pixels that are free at that instant.
  for (NoiseEvent& n : noise_events_) {
    if (n.consumed) continue;
    PixelState& s = states_[n.index];
    model_.advance_free(s, n.index, n.t, out);
    apply_noise(n.index, s, n, static_cast<double>(s.bg_lux), true);
    schedule(n.index, s);
  }
  // Free pixels' own actions (resets, crossings while relaxing) due in this window: every pixel
  // with one is run to the window end in one go (its input is constant and no noise is left for
  // it), in index order for memory locality.
  due_.clear();
  std::vector<HeapEntry>& bucket = wheel_[static_cast<std::size_t>(window_index_ % kWheelSize)];
  for (const HeapEntry& e : bucket) {
    if (states_[e.index].generation == e.generation) due_.push_back(e.index);  // else stale
  }
  bucket.clear();
  std::sort(due_.begin(), due_.end());
  for (std::uint32_t index : due_) prefetch_state(index);
  for (std::uint32_t index : due_) {
    PixelState& s = states_[index];
    model_.advance_free(s, index, w1, out);
    schedule(index, s);
  }
  output_.flush(w0_us, w1_us, sink, stats_);
}

void SparseEmulator::build_grid(double w0, double w1) {
  breakpoints_.clear();
  source_.breakpoints(w0, w1, breakpoints_);
  std::sort(breakpoints_.begin(), breakpoints_.end());
  nodes_.clear();
  nodes_.push_back(w0);
  for (double b : breakpoints_) {
    if (b > nodes_.back() && b < w1) nodes_.push_back(b);
  }
  nodes_.push_back(w1);

  grid_.clear();
  before_.clear();
  after_.clear();
  const std::size_t m = tx_count_;
  scratch_a_.resize(m);
  scratch_b_.resize(m);
  scratch_m_.resize(m);
  prev_end_.resize(m);
  for (std::size_t q = 0; q + 1 < nodes_.size(); ++q) {
    const double a = nodes_[q];
    const double b = nodes_[q + 1];
    double path = 0.0;
    for (std::size_t j = 0; j < m; ++j) {
      scratch_a_[j] = source_.transmitter(j, a, Side::kAfter);
      scratch_b_[j] = source_.transmitter(j, b, Side::kBefore);
      scratch_m_[j] = source_.transmitter(j, 0.5 * (a + b), Side::kAfter);
      const double d = std::hypot(scratch_m_[j].x_px - scratch_a_[j].x_px, scratch_m_[j].y_px - scratch_a_[j].y_px) +
                       std::hypot(scratch_b_[j].x_px - scratch_m_[j].x_px, scratch_b_[j].y_px - scratch_m_[j].y_px);
      path = std::max(path, d);
    }
    int n = std::clamp(static_cast<int>(std::ceil(path / config_.max_motion_px)), 1, kMaxStepsPerSegment);
    // Optionally, a modulation ramp much shorter than the fastest photoreceptor time constant is
    // taken as a step at its middle (see EmulatorConfig::max_ramp_relaxation).
    bool ramp_as_step = false;
    if (n == 1 && (b - a) * ramp_rate_limit_ <= config_.max_ramp_relaxation) {
      for (std::size_t j = 0; j < m; ++j) ramp_as_step = ramp_as_step || scratch_a_[j].modulation != scratch_b_[j].modulation;
    }
    if (ramp_as_step) n = 2;
    for (int i = 0; i < n; ++i) {
      GridPoint g{a + (b - a) * i / n, next_serial(grid_serial_), false};
      if (i == 0) {
        for (std::size_t j = 0; j < m; ++j) {
          const TransmitterSample& left = (q == 0) ? scratch_a_[j] : prev_end_[j];
          g.jump = g.jump || !same_sample(left, scratch_a_[j]);
          before_.push_back(left);
          after_.push_back(scratch_a_[j]);
        }
      } else if (ramp_as_step) {
        g.jump = true;
        for (std::size_t j = 0; j < m; ++j) {
          TransmitterSample left = scratch_m_[j];
          TransmitterSample right = scratch_m_[j];
          left.modulation = scratch_a_[j].modulation;
          right.modulation = scratch_b_[j].modulation;
          before_.push_back(left);
          after_.push_back(right);
        }
      } else {
        for (std::size_t j = 0; j < m; ++j) {
          const TransmitterSample smp = (2 * i == n) ? scratch_m_[j] : source_.transmitter(j, g.t, Side::kAfter);
          before_.push_back(smp);
          after_.push_back(smp);
        }
      }
      grid_.push_back(g);
    }
    prev_end_ = scratch_b_;
  }
  grid_.push_back(GridPoint{w1, next_serial(grid_serial_), false});
  for (std::size_t j = 0; j < m; ++j) {
    before_.push_back(prev_end_[j]);
    after_.push_back(prev_end_[j]);
  }
  before_prep_.resize(before_.size());
  after_prep_.resize(after_.size());
  for (std::size_t i = 0; i < before_.size(); ++i) {
    before_prep_[i] = prepare(before_[i]);
    after_prep_[i] = prepare(after_[i]);
  }
}

SparseEmulator::Prepared SparseEmulator::prepare(const TransmitterSample& smp) noexcept {
  Prepared p{};
  p.x = smp.x_px;
  p.y = smp.y_px;
  p.radius = smp.radius_px();
  p.lit = smp.modulation > 0.0;
  p.gaussian = smp.shape == TransmitterSample::Shape::kGaussian;
  p.sample = &smp;
  if (p.gaussian) {
    const GaussianFootprint& g = smp.gaussian;
    p.qc2 = g.cutoff_sigmas * g.cutoff_sigmas;
    const double floor = std::exp(-0.5 * p.qc2);
    p.amp = smp.modulation * g.peak_lux / (1.0 - floor);
    p.offset = p.amp * floor;
    p.c = std::cos(g.angle_rad);
    p.s = std::sin(g.angle_rad);
    p.inv_major = 1.0 / g.sigma_major_px;
    p.inv_minor = 1.0 / g.sigma_minor_px;
  }
  return p;
}

double SparseEmulator::Prepared::irradiance_at(double px, double py) const noexcept {
  if (!lit) return 0.0;
  if (!gaussian) return sample->irradiance_at(px, py);
  const double dx = px - x;
  const double dy = py - y;
  const double a = (dx * c + dy * s) * inv_major;
  const double b = (-dx * s + dy * c) * inv_minor;
  const double q2 = a * a + b * b;
  if (q2 >= qc2) return 0.0;
  return amp * std::exp(-0.5 * q2) - offset;
}

double SparseEmulator::irradiance(std::uint32_t index, double x, double y, const Prepared* samples) const {
  double lux = static_cast<double>(background_[index]);
  for (std::size_t j = 0; j < tx_count_; ++j) lux += samples[j].irradiance_at(x, y);
  return static_cast<double>(static_cast<float>(lux));  // float-exact, so the per-pixel cache is exact
}

std::uint32_t SparseEmulator::first_noise(const PixelState& s) const noexcept {
  return s.noise_window == window_serial_ ? s.noise_head : kNone;
}

void SparseEmulator::draw_noise(double w1) {
  noise_events_.clear();
  draws_.clear();
  const double rate_per_us = noise_.total_rate_hz() * 1e-6;
  while (next_noise_us_ < w1) {
    draws_.push_back(noise_.draw(rng_));
    noise_events_.push_back(NoiseEvent{next_noise_us_, 0, kNone, noise_serial_++, draws_.back().kind,
                                       draws_.back().on, false});
    next_noise_us_ += rng_.exponential() / rate_per_us;
  }
  // Random look-ups into the alias tables and the pixel states: issue them all before using
  // any, so that their memory latencies overlap.
  for (const NoiseField::Draw& d : draws_) noise_.prefetch(d);
  for (std::size_t i = 0; i < draws_.size(); ++i) {
    noise_.resolve(draws_[i]);
    noise_events_[i].index = draws_[i].index;
    prefetch_state(draws_[i].index);
  }
  // Per-pixel lists in time order (built back to front).
  for (std::size_t i = noise_events_.size(); i-- > 0;) {
    NoiseEvent& n = noise_events_[i];
    PixelState& s = states_[n.index];
    n.next = first_noise(s);
    s.noise_window = window_serial_;
    s.noise_head = static_cast<std::uint32_t>(i);
  }
}

void SparseEmulator::prefetch_state(std::uint32_t index) const noexcept {
#if defined(__GNUC__) || defined(__clang__)
  const char* p = reinterpret_cast<const char*>(&states_[index]);
  __builtin_prefetch(p);
  __builtin_prefetch(p + sizeof(PixelState) - 1);
#else
  (void)index;
#endif
}

void SparseEmulator::apply_noise(std::uint32_t index, PixelState& s, NoiseEvent& n, double lux, bool free) {
  n.consumed = true;
  if (n.kind == EventKind::kShot && lux > static_cast<double>(s.bg_lux)) {
    // Thinning: the shot rate falls with irradiance, so the lit pixel keeps r(I)/r(B) of them.
    const double r_bg = shot_rate_hz(config_.pixel, static_cast<double>(s.bg_lux));
    const double keep = r_bg > 0.0 ? shot_rate_hz(config_.pixel, lux) / r_bg : 0.0;
    if (hash_uniform(config_.pixel.seed, PixelModel::kStreamThinning, n.serial) >= keep) {
      ++stats_.shot_thinned;
      return;
    }
  }
  if (!model_.noise(s, index, n.kind, n.on, free, output_.buffer())) ++stats_.noise_blind;
}

void SparseEmulator::schedule(std::uint32_t index, PixelState& s) {
  ++s.generation;
  const double t = model_.next_free_action(s);
  if (t < std::numeric_limits<double>::infinity()) {
    const HeapEntry e{t, index, s.generation};
    const auto w = static_cast<std::int64_t>(std::floor(t / static_cast<double>(config_.window_us)));
    if (w < window_index_ + kWheelSize) {
      wheel_[static_cast<std::size_t>(std::max(w, window_index_) % kWheelSize)].push_back(e);
    } else {
      overflow_.push_back(e);
      std::push_heap(overflow_.begin(), overflow_.end(), [](const HeapEntry& a, const HeapEntry& b) { return heap_later(a, b); });
    }
  }
}

void SparseEmulator::catch_up(std::uint32_t index, PixelState& s, double t) {
  RawEventBuffer& out = output_.buffer();
  for (std::uint32_t i = first_noise(s); i != kNone; i = noise_events_[i].next) {
    NoiseEvent& n = noise_events_[i];
    if (n.consumed) continue;
    if (n.t > t) break;
    model_.advance_free(s, index, n.t, out);
    apply_noise(index, s, n, static_cast<double>(s.bg_lux), true);
  }
  model_.advance_free(s, index, t, out);
}

void SparseEmulator::drive(std::uint32_t index, PixelState& s, double ta, double tb, double ia, double ib) {
  RawEventBuffer& out = output_.buffer();
  double i0 = ia;
  for (std::uint32_t i = first_noise(s); i != kNone; i = noise_events_[i].next) {
    NoiseEvent& n = noise_events_[i];
    if (n.consumed) continue;
    if (n.t > tb) break;
    const double lux = ia + (ib - ia) * (n.t - ta) / (tb - ta);
    model_.step(s, index, n.t, i0, lux, out);
    i0 = lux;
    apply_noise(index, s, n, lux, false);
  }
  model_.step(s, index, tb, i0, ib, out);
  ++stats_.steps;
}

void SparseEmulator::drive_steps() {
  const std::size_t m = tx_count_;
  const int width = geometry_.width;
  const int height = geometry_.height;
  for (std::size_t g = 0; g + 1 < grid_.size(); ++g) {
    const double ta = grid_[g].t;
    const double tb = grid_[g + 1].t;
    const Prepared* at_a = after_prep_.data() + g * m;
    const Prepared* at_b = before_prep_.data() + (g + 1) * m;
    for (std::size_t j = 0; j < m; ++j) {
      const Prepared& A = at_a[j];
      const Prepared& B = at_b[j];
      if (!A.lit && !B.lit) continue;
      const double ra = A.radius;
      const double rb = B.radius;
      const int x0 = std::max(0, static_cast<int>(std::ceil(std::min(A.x - ra, B.x - rb))));
      const int x1 = std::min(width - 1, static_cast<int>(std::floor(std::max(A.x + ra, B.x + rb))));
      const int y0 = std::max(0, static_cast<int>(std::ceil(std::min(A.y - ra, B.y - rb))));
      const int y1 = std::min(height - 1, static_cast<int>(std::floor(std::max(A.y + ra, B.y + rb))));
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          const auto index = static_cast<std::uint32_t>(y * width + x);
          PixelState& s = states_[index];
          // i_cache holds the pixel's irradiance at grid point cache_serial (value before it):
          // it doubles as the "already done for another transmitter" mark of this step.
          if (s.cache_serial == grid_[g + 1].serial) continue;
          const double ia = (s.cache_serial == grid_[g].serial && !grid_[g].jump)
                                ? static_cast<double>(s.i_cache)
                                : irradiance(index, x, y, at_a);
          const double ib = irradiance(index, x, y, at_b);
          const double bg = static_cast<double>(s.bg_lux);
          s.i_cache = static_cast<float>(ib);
          s.cache_serial = grid_[g + 1].serial;
          if (ia == bg && ib == bg) continue;  // unlit on this step: stays free
          if (s.drive_window != window_serial_) {
            s.drive_window = window_serial_;
            ++s.generation;  // its scheduled free action, if any, is replaced
            driven_.push_back(index);
          }
          if (s.t < ta) catch_up(index, s, ta);
          drive(index, s, ta, tb, ia, ib);
        }
      }
    }
  }
}

}  // namespace evlink::sim::emulator
