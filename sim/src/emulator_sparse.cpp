// Exact, sparse event emulator (algorithm in sparse_emulator.hpp, model in pixel_model.hpp).
#include "evlink/sim/emulator/sparse_emulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <new>
#include <stdexcept>

#include "evlink/core/error.hpp"

namespace evlink::sim::emulator {
namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr std::uint32_t kSerialLimit = 0xF0000000U;  // renumber before the 32-bit counters wrap
constexpr int kMaxStepsPerSegment = 100000;
constexpr std::int64_t kWheelSize = SparseEmulatorWheel::kSize;
// How far ahead random pixel states are prefetched: enough misses in flight to cover the memory
// latency, few enough that the lines are still in L1/L2 when used.
constexpr std::size_t kPrefetchAhead = 16;

// A hint only (PixelState is one aligned line); compiles to nothing where unsupported.
inline void prefetch(const void* p) noexcept {
#if defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(p);
#else
  (void)p;
#endif
}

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
  // Free pixels are solved in closed form under a constant B: a moving background would be
  // silently frozen. make_emulator() takes such a source to the KeyframeEmulator.
  require(!source.background_dynamic(), "source.background",
          "moves (camera ego-motion); the sparse emulator needs a static background: use make_emulator / "
          "KeyframeEmulator");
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
  // Per-pixel state is created only where the light changes (state()): the array is reserved,
  // not written, and costs memory only where it is used.
  const std::size_t n = background_.size();
  tiles_x_ = (static_cast<std::uint32_t>(geometry_.width) + 7U) / 8U;
  const std::size_t slots = static_cast<std::size_t>(tiles_x_) * ((static_cast<std::size_t>(geometry_.height) + 7U) / 8U) * 64U;
  states_ = LazyPixelArray<PixelState>(slots);
  drive_ = LazyPixelArray<DriveState>(slots);
  stored_ = PixelBits(n);
  special_ = PixelBits(n);
  noisy_ = PixelBits(n);
}

PixelState SparseEmulator::pixel(std::uint16_t x, std::uint16_t y) const {
  if (!geometry_.contains(x, y)) throw std::out_of_range("SparseEmulator::pixel: outside the array");
  const auto index = static_cast<std::uint32_t>(static_cast<std::size_t>(y) * geometry_.width + x);
  return stored_.test(index) ? states_[slot(index)] : virtual_state(index);
}

PixelState SparseEmulator::virtual_state(std::uint32_t index) const {
  PixelState s;
  model_.init(s, index, static_cast<double>(background_[index]), 0.0);
  if (special_.test(index)) {
    for (const Carry& c : carries_) {
      if (c.index != index) continue;
      // As the full path leaves it after a noise event on a free pixel: armed again at t_blind
      // with V_ref = V(t_blind) = u_bg already set.
      s.t = c.t;
      s.t_blind = c.t_blind;
      break;
    }
  }
  return s;
}

void SparseEmulator::store(std::uint32_t index, const PixelState& s) {
  if (special_.test(index)) drop_carry(index);
  ::new (&states_[slot(index)]) PixelState(s);
  stored_.set(index);
  special_.set(index);
  ++stored_pixels_;
}

PixelState& SparseEmulator::state(std::uint32_t index, std::uint32_t at) {
  if (!stored_.test(index)) store(index, virtual_state(index));
  return states_[at];
}

void SparseEmulator::add_carry(std::uint32_t index, double t, double t_blind) {
  carries_.push_back(Carry{index, t, t_blind});
  special_.set(index);
}

void SparseEmulator::drop_carry(std::uint32_t index) {
  for (std::size_t i = 0; i < carries_.size(); ++i) {
    if (carries_[i].index != index) continue;
    carries_[i] = carries_.back();
    carries_.pop_back();
    special_.reset(index);
    return;
  }
}

void SparseEmulator::expire_carries(double w0) {
  // A carried pixel armed again by w0 is exactly an untouched one from then on.
  for (std::size_t i = 0; i < carries_.size();) {
    if (carries_[i].t_blind <= w0) {
      special_.reset(carries_[i].index);
      carries_[i] = carries_.back();
      carries_.pop_back();
    } else {
      ++i;
    }
  }
}

std::uint32_t SparseEmulator::noise_slot(std::uint32_t index) const noexcept {
  // Fibonacci hashing (the product's high bits), linear probing to the pixel's slot or a free one.
  std::uint32_t h = (index * 0x9E3779B1U) >> noise_shift_;
  while (noise_slots_[h].index != index && noise_slots_[h].index != kNone) h = (h + 1) & noise_mask_;
  return h;
}

std::uint32_t SparseEmulator::first_noise(std::uint32_t index) const noexcept {
  return noisy_.test(index) ? noise_slots_[noise_slot(index)].head : kNone;
}

std::uint32_t& SparseEmulator::noise_head(std::uint32_t index) {
  const std::uint32_t h = noise_slot(index);
  if (noise_slots_[h].index == kNone) {
    noise_slots_[h] = NoiseSlot{index, kNone};
    noisy_.set(index);
  }
  return noise_slots_[h].head;
}

void SparseEmulator::reset_noise_index(std::size_t events) {
  // At most half full, so that probes stay short; the table is small (8 B per slot).
  std::size_t size = 16;
  int bits = 4;
  for (; size < 2 * events; size *= 2) ++bits;
  noise_slots_.assign(size, NoiseSlot{kNone, kNone});
  noise_mask_ = static_cast<std::uint32_t>(size - 1);
  noise_shift_ = 32 - bits;
}

std::uint32_t SparseEmulator::next_serial(std::uint32_t& counter) { return ++counter; }

void SparseEmulator::renumber_if_needed() {
  // Serial counters are 32-bit; before one could wrap (after ~10^9 grid points, a day of
  // simulated time), forget every serial stored in the pixels. Done between windows only.
  if (window_serial_ < kSerialLimit && grid_serial_ < kSerialLimit) return;
  for (DriveState& d : drive_) {
    if (d.cache_serial == 0 && d.drive_window == 0) continue;  // leave untouched pages uncommitted
    d.cache_serial = 0;
    d.drive_window = 0;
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

  expire_carries(w0);
  build_grid(w0, w1);
  draw_noise(w0, w1);
  driven_.clear();
  drive_steps();
  // Driven pixels become free. Those still lit at the window end will almost surely be driven
  // again next window: their scheduling waits until that is known (saves a heap entry each).
  const std::uint32_t last_point = grid_.back().serial;
  for (std::uint32_t index : deferred_) {
    if (drive_[slot(index)].drive_window != window_serial_) schedule(index, states_[slot(index)]);
  }
  deferred_.clear();
  for (std::uint32_t index : driven_) {
    PixelState& s = states_[slot(index)];
    const DriveState& d = drive_[slot(index)];
    if (s.t == w1 && d.cache_serial == last_point && d.i_cache != background_[index]) {
      deferred_.push_back(index);
    } else {
      schedule(index, s);
    }
  }

  apply_free_noise(w1);
  run_due(w1);
  for (const NoiseEvent& n : noise_events_) noisy_.reset(n.index);
  output_.flush(w0_us, w1_us, sink, stats_);
}

void SparseEmulator::apply_free_noise(double w1) {
  // Noise on pixels that are free at that instant. Most are untouched (no state to read); the
  // stored states among them are random pixels, each a line fill, prefetched a fixed distance
  // ahead so that the misses overlap without the lines being evicted before their use.
  RawEventBuffer& out = output_.buffer();
  const std::size_t n_events = noise_events_.size();
  auto prefetch_stored = [&](std::size_t i) {
    if (stored_.test(noise_events_[i].index)) prefetch_state(noise_events_[i].index);
  };
  for (std::size_t i = 0; i < std::min(n_events, kPrefetchAhead); ++i) prefetch_stored(i);
  for (std::size_t i = 0; i < n_events; ++i) {
    if (i + kPrefetchAhead < n_events) prefetch_stored(i + kPrefetchAhead);
    NoiseEvent& n = noise_events_[i];
    if (n.consumed) continue;
    if (!special_.test(n.index) && !n.shared) {
      emit_untouched_noise(n, w1);
      continue;
    }
    // Events are in draw order, not time order: a pixel's events go in one go, from its first.
    const std::uint32_t first = n.shared ? first_noise(n.index) : static_cast<std::uint32_t>(i);
    if (!stored_.test(n.index)) {
      apply_virtual_noise(first, w1);
      continue;
    }
    PixelState& s = states_[slot(n.index)];
    const auto bg = static_cast<double>(background_[n.index]);
    for (std::uint32_t k = first; k != kNone; k = noise_events_[k].next) {
      NoiseEvent& m = noise_events_[k];
      if (m.consumed) continue;  // applied while the pixel was driven
      model_.advance_free(s, m.index, m.t, out);
      apply_noise(m.index, s, m, bg, true);
    }
    schedule(n.index, s);
  }
}

void SparseEmulator::emit_untouched_noise(NoiseEvent& n, double w1) {
  // The pixel sits at V = V_ref = u_bg, armed, its input constant: the event goes out at once
  // (PixelModel::noise), and the reset at the end of its blind period finds V = u_bg again, so
  // nothing of the pixel changes except that it is blind until then. That matters only if the
  // blind period outlasts this window (no other noise event hits the pixel in this one).
  n.consumed = true;
  const double latency = model_.latency_us(n.bits);
  output_.buffer().push_back(model_.event_at(n.index, n.t + latency, n.on, n.kind));
  const double t_blind = model_.blind_until(n.t, latency);
  if (t_blind > w1) add_carry(n.index, n.t, t_blind);
}

void SparseEmulator::apply_virtual_noise(std::uint32_t first, double w1) {
  // A pixel without stored state (untouched or carried) hit more than once in this window, or
  // while carried: its events, all free (the pixel was not driven in this window), go through
  // the full model on a temporary state, which is stored only if it is no longer settled on its
  // background (noise alone leaves it settled: V_ref is reset to V(t_blind) = u_bg).
  const std::uint32_t index = noise_events_[first].index;
  PixelState s = virtual_state(index);
  RawEventBuffer& out = output_.buffer();
  const auto bg = static_cast<double>(background_[index]);
  for (std::uint32_t i = first; i != kNone; i = noise_events_[i].next) {
    NoiseEvent& n = noise_events_[i];
    if (n.consumed) continue;
    model_.advance_free(s, index, n.t, out);
    apply_noise(index, s, n, bg, true);
  }
  if (special_.test(index)) drop_carry(index);
  if (s.v == s.u_bg && s.v_ref == s.u_bg && !s.reset_pending) {
    if (s.t_blind > w1) add_carry(index, s.t, s.t_blind);
    return;
  }
  store(index, s);
  schedule(index, states_[slot(index)]);
}

void SparseEmulator::run_due(double w1) {
  // Free pixels' own actions (resets, crossings while relaxing) due in this window: every pixel
  // with one is run to the window end in one go (its input is constant and no noise is left for
  // it), in index order for memory locality.
  RawEventBuffer& out = output_.buffer();
  due_.clear();
  std::vector<HeapEntry>& bucket = wheel_[static_cast<std::size_t>(window_index_ % kWheelSize)];
  const std::size_t n_bucket = bucket.size();
  for (std::size_t i = 0; i < std::min(n_bucket, kPrefetchAhead); ++i) prefetch_state(bucket[i].index);
  for (std::size_t i = 0; i < n_bucket; ++i) {
    if (i + kPrefetchAhead < n_bucket) prefetch_state(bucket[i + kPrefetchAhead].index);
    const HeapEntry& e = bucket[i];
    if (states_[slot(e.index)].generation == e.generation) due_.push_back(e.index);  // else stale
  }
  bucket.clear();
  std::sort(due_.begin(), due_.end());
  const std::size_t n_due = due_.size();
  for (std::size_t i = 0; i < std::min(n_due, kPrefetchAhead); ++i) prefetch_state(due_[i]);
  for (std::size_t i = 0; i < n_due; ++i) {
    if (i + kPrefetchAhead < n_due) prefetch_state(due_[i + kPrefetchAhead]);
    const std::uint32_t index = due_[i];
    PixelState& s = states_[slot(index)];
    model_.advance_free(s, index, w1, out);
    schedule(index, s);
  }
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
  factors_.clear();
  for (std::size_t i = 0; i < before_.size(); ++i) {
    before_prep_[i] = prepare(before_[i]);
    after_prep_[i] = prepare(after_[i]);
    tabulate(before_prep_[i]);
    tabulate(after_prep_[i]);
  }
}

void SparseEmulator::tabulate(Prepared& p) {
  p.separable = p.lit && p.gaussian && p.s == 0.0;
  if (!p.separable) return;
  // One pixel of margin beyond the support, so that every pixel with q² < q_c² is in the table.
  p.bx0 = static_cast<int>(std::floor(p.x - p.radius)) - 1;
  p.by0 = static_cast<int>(std::floor(p.y - p.radius)) - 1;
  p.bw = static_cast<int>(std::ceil(p.x + p.radius)) + 2 - p.bx0;
  p.bh = static_cast<int>(std::ceil(p.y + p.radius)) + 2 - p.by0;
  p.fx_off = factors_.size();
  for (int i = 0; i < p.bw; ++i) {
    const double a = (static_cast<double>(p.bx0 + i) - p.x) * p.c * p.inv_major;  // as irradiance_at, dy·s = 0
    factors_.push_back(std::exp(-0.5 * a * a));
  }
  p.fy_off = factors_.size();
  for (int j = 0; j < p.bh; ++j) {
    const double b = (static_cast<double>(p.by0 + j) - p.y) * p.c * p.inv_minor;
    factors_.push_back(std::exp(-0.5 * b * b));
  }
}

SparseEmulator::Prepared SparseEmulator::prepare(const TransmitterSample& smp) noexcept {
  Prepared p{};
  p.x = smp.x_px;
  p.y = smp.y_px;
  p.radius = smp.radius_px();
  p.lit = smp.modulation > 0.0;
  p.gaussian = smp.shape == TransmitterSample::Shape::kGaussian;
  if (!p.gaussian) {
    const StencilFootprint& st = smp.stencil;
    // Cell coordinate of pixel px: px + (origin − centre); its integer part and fraction.
    const double gx = st.origin_x - smp.x_px;
    const double gy = st.origin_y - smp.y_px;
    const double fx = std::floor(gx);
    const double fy = std::floor(gy);
    const double tx = gx - fx;
    const double ty = gy - fy;
    p.values = st.values.data();
    p.width = st.width;
    p.height = st.height;
    p.ix0 = static_cast<long>(fx);
    p.iy0 = static_cast<long>(fy);
    // Pixel px reads cells ix0 + px and ix0 + px + 1: some lie on the grid iff
    // −ix0 − 1 ≤ px ≤ width − 1 − ix0 (the grid's box, tighter than the circle of radius_px()).
    p.x_lo = -fx - 1.0;
    p.x_hi = static_cast<double>(st.width) - 1.0 - fx;
    p.y_lo = -fy - 1.0;
    p.y_hi = static_cast<double>(st.height) - 1.0 - fy;
    p.amp = smp.modulation * st.scale;
    p.w00 = (1 - tx) * (1 - ty);
    p.w10 = tx * (1 - ty);
    p.w01 = (1 - tx) * ty;
    p.w11 = tx * ty;
  } else {
    const GaussianFootprint& g = smp.gaussian;
    p.qc2 = g.cutoff_sigmas * g.cutoff_sigmas;
    const double floor = std::exp(-0.5 * p.qc2);
    p.amp = smp.modulation * g.peak_lux / (1.0 - floor);
    p.offset = p.amp * floor;
    p.c = std::cos(g.angle_rad);
    p.s = std::sin(g.angle_rad);
    p.inv_major = 1.0 / g.sigma_major_px;
    p.inv_minor = 1.0 / g.sigma_minor_px;
    p.x_lo = p.x - p.radius;
    p.x_hi = p.x + p.radius;
    p.y_lo = p.y - p.radius;
    p.y_hi = p.y + p.radius;
  }
  return p;
}

double SparseEmulator::Prepared::stencil_at(int px, int py) const noexcept {
  const long i = ix0 + px;
  const long j = iy0 + py;
  auto at = [&](long ci, long cj) -> double {
    if (ci < 0 || cj < 0 || ci >= width || cj >= height) return 0.0;
    return static_cast<double>(values[static_cast<std::size_t>(cj) * static_cast<std::size_t>(width) + static_cast<std::size_t>(ci)]);
  };
  return amp * (w00 * at(i, j) + w10 * at(i + 1, j) + w01 * at(i, j + 1) + w11 * at(i + 1, j + 1));
}

double SparseEmulator::Prepared::irradiance_at(int px, int py, const double* factors) const noexcept {
  if (!lit) return 0.0;
  if (!gaussian) return stencil_at(px, py);
  const double dx = px - x;
  const double dy = py - y;
  const double a = (dx * c + dy * s) * inv_major;
  const double b = (-dx * s + dy * c) * inv_minor;
  const double q2 = a * a + b * b;
  if (q2 >= qc2) return 0.0;
  if (separable) {
    return amp * (factors[fx_off + static_cast<std::size_t>(px - bx0)] * factors[fy_off + static_cast<std::size_t>(py - by0)]) -
           offset;
  }
  return amp * std::exp(-0.5 * q2) - offset;
}

double SparseEmulator::irradiance(std::uint32_t index, int x, int y, const Prepared* samples) const {
  double lux = static_cast<double>(background_[index]);
  for (std::size_t j = 0; j < tx_count_; ++j) lux += samples[j].irradiance_at(x, y, factors_.data());
  return static_cast<double>(static_cast<float>(lux));  // float-exact, so the per-pixel cache is exact
}

void SparseEmulator::draw_noise(double w0, double w1) {
  noise_events_.clear();
  draws_.clear();
  // The superposed process on [w0, w1): its count, then that many independent uniform instants.
  // Window boundaries are fixed multiples of window_us, so the draws do not depend on how the
  // caller's generate() calls cut the time.
  const std::uint64_t count = poisson(rng_, noise_.total_rate_hz() * 1e-6 * (w1 - w0));
  for (std::uint64_t i = 0; i < count; ++i) {
    const double t = w0 + (w1 - w0) * rng_.uniform();
    draws_.push_back(noise_.draw(rng_));
    // The alias look-ups are random: started here, while the rest is drawn, and completed below.
    noise_.prefetch(draws_.back());
    noise_events_.push_back(NoiseEvent{t, 0, kNone, rng_.next(), draws_.back().kind, draws_.back().on, false, false});
  }
  for (std::size_t i = 0; i < draws_.size(); ++i) {
    noise_.resolve(draws_[i]);
    noise_events_[i].index = draws_[i].index;
  }
  // Per-pixel lists in time order, by insertion: a pixel is hit twice in a window with
  // probability r·W (≈ 0.3 % at 3 Hz), so lists are short. The flags are reset after the window.
  reset_noise_index(noise_events_.size());
  for (std::size_t i = 0; i < noise_events_.size(); ++i) {
    NoiseEvent& n = noise_events_[i];
    const auto self = static_cast<std::uint32_t>(i);
    std::uint32_t& head = noise_head(n.index);
    if (head == kNone) {
      head = self;
      continue;
    }
    n.shared = true;
    noise_events_[head].shared = true;
    if (n.t < noise_events_[head].t) {
      n.next = head;
      head = self;
      continue;
    }
    std::uint32_t p = head;
    while (noise_events_[p].next != kNone && noise_events_[noise_events_[p].next].t <= n.t) p = noise_events_[p].next;
    n.next = noise_events_[p].next;
    noise_events_[p].next = self;
  }
}

void SparseEmulator::prefetch_state(std::uint32_t index) const noexcept { prefetch(&states_[slot(index)]); }

void SparseEmulator::apply_noise(std::uint32_t index, PixelState& s, NoiseEvent& n, double lux, bool free) {
  n.consumed = true;
  const auto bg = static_cast<double>(background_[index]);
  if (!free && n.kind == EventKind::kShot && lux > bg) {
    // Thinning: the shot rate falls with irradiance, so the lit pixel keeps r(I)/r(B) of them.
    const double r_bg = shot_rate_hz(config_.pixel, bg);
    const double keep = r_bg > 0.0 ? shot_rate_hz(config_.pixel, lux) / r_bg : 0.0;
    if (to_unit_open(mix64(n.bits ^ (PixelModel::kStreamThinning * 0x9e3779b97f4a7c15ULL))) >= keep) {
      ++stats_.shot_thinned;
      return;
    }
  }
  if (!model_.noise(s, index, n.kind, n.on, free, n.bits, output_.buffer())) ++stats_.noise_blind;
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
  for (std::uint32_t i = first_noise(index); i != kNone; i = noise_events_[i].next) {
    NoiseEvent& n = noise_events_[i];
    if (n.consumed) continue;
    if (n.t > t) break;
    model_.advance_free(s, index, n.t, out);
    apply_noise(index, s, n, static_cast<double>(background_[index]), true);
  }
  model_.advance_free(s, index, t, out);
}

void SparseEmulator::drive(std::uint32_t index, PixelState& s, double ta, double tb, double ia, double ib, double ua,
                           double ub) {
  RawEventBuffer& out = output_.buffer();
  ++stats_.steps;
  if (first_noise(index) == kNone) {  // the usual case: one step, both logarithms known
    model_.step_with_log(s, index, tb, ia, ib, ua, ub, out);
    return;
  }
  double i0 = ia;
  for (std::uint32_t i = first_noise(index); i != kNone; i = noise_events_[i].next) {
    NoiseEvent& n = noise_events_[i];
    if (n.consumed) continue;
    if (n.t > tb) break;
    const double lux = ia + (ib - ia) * (n.t - ta) / (tb - ta);
    model_.step(s, index, n.t, i0, lux, out);
    i0 = lux;
    apply_noise(index, s, n, lux, false);
  }
  model_.step(s, index, tb, i0, ib, out);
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
      const int x0 = std::max(0, static_cast<int>(std::ceil(std::min(A.x_lo, B.x_lo))));
      const int x1 = std::min(width - 1, static_cast<int>(std::floor(std::max(A.x_hi, B.x_hi))));
      const int y0 = std::max(0, static_cast<int>(std::ceil(std::min(A.y_lo, B.y_lo))));
      const int y1 = std::min(height - 1, static_cast<int>(std::floor(std::max(A.y_hi, B.y_hi))));
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          const auto index = static_cast<std::uint32_t>(y * width + x);
          const std::uint32_t at = slot(static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y));
          DriveState& d = drive_[at];
          // i_cache holds the pixel's irradiance at grid point cache_serial (value before it):
          // it doubles as the "already done for another transmitter" mark of this step.
          if (d.cache_serial == grid_[g + 1].serial) continue;
          const bool cached = d.cache_serial == grid_[g].serial && !grid_[g].jump;
          const double ia = cached ? static_cast<double>(d.i_cache) : irradiance(index, x, y, at_a);
          const double ib = irradiance(index, x, y, at_b);
          const auto bg = static_cast<double>(background_[index]);
          d.cache_serial = grid_[g + 1].serial;
          d.i_cache = static_cast<float>(ib);
          if (ia == bg && ib == bg) continue;  // unlit on this step: stays free (u_cache not kept)
          PixelState& s = state(index, at);
          // A cached start that is not the background was the end of a lit step, whose u_cache
          // was kept.
          const double ua = (ia == bg) ? s.u_bg : cached ? d.u_cache : model_.log_intensity(ia);
          const double ub = (ib == ia) ? ua : (ib == bg) ? s.u_bg : model_.log_intensity(ib);
          d.u_cache = ub;
          if (d.drive_window != window_serial_) {
            d.drive_window = window_serial_;
            ++s.generation;  // its scheduled free action, if any, is replaced
            driven_.push_back(index);
          }
          if (s.t < ta) catch_up(index, s, ta);
          drive(index, s, ta, tb, ia, ib, ua, ub);
        }
      }
    }
  }
}

}  // namespace evlink::sim::emulator
