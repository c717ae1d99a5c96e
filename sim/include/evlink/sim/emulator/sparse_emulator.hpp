// Exact, sparse event emulator: work in proportion to the pixels where the light changes.
//
// Time is cut into output windows (window_us). In each window:
//  1. Grid. The window is split at the source's breakpoints (modulation edges) and, between them,
//     into steps on which no transmitter moves more than max_motion_px. Transmitters are sampled at
//     the grid points (one-sided values at breakpoints); each pixel's irradiance is linear in time
//     between two samples. Optionally (max_ramp_relaxation > 0) a ramp shorter than
//     max_ramp_relaxation / k_max becomes a step at its middle (k_max = 2π cutoff_max_hz).
//  2. Driven pixels. For each step and each transmitter that is on at either end, the pixels of
//     its swept bounding box whose irradiance differs from the background are integrated exactly
//     over the step (PixelModel::step: closed form + bracketed Newton for each threshold
//     crossing). A pixel that was free before is first brought to the step start in closed form.
//  3. Noise. The array-wide Poisson noise of rate R = Σ r_k is drawn per window: N ~ Poisson(R·W)
//     events at independent uniform instants (a Poisson process given its count), the pixel by
//     alias sampling (NoiseField), each pixel's events linked in time order; an event on a driven pixel is applied inside its integration,
//     one on a free pixel after bringing the pixel to that instant. A pixel the light has never
//     changed sits at V = V_ref = u_bg and has no stored state ("untouched"): a noise event there
//     goes out at once, and its only trace is the blind period, kept in a short list ("carries")
//     when it outlasts the window. Noise alone never gives an untouched pixel a state.
//  4. Free pixels. A pixel not driven has a constant input u_bg, so its future is closed form: the
//     time of its next action (end of blind period, or threshold crossing while V relaxes) goes into
//     a timing wheel of one bucket per window (a heap beyond its horizon); settled pixels have no
//     entry and cost nothing. Each window runs its due pixels, in index order, to the window end.
//  5. Output. Events (stamped t_cross + latency, floor to µs) are counting-sorted per window,
//     thinned by the optional ERC and passed to the sink. Events stamped past the window wait for
//     the next one.
// Memory: per-pixel state (64 + 24 B/px) only where the light has changed (lazily committed pages;
// the states of an 8 × 8-pixel tile are one 4 KiB page), 1 + 1 + 1 bit/px of flags, the background and the alias tables,
// one window of events and the wheel of unsettled pixels; nothing grows with the run length.
// Determinism: per-pixel parameters and signal latencies are hashed from (seed, pixel, ordinal);
// the noise (counts, instants, pixels, latencies) uses a seeded sequential generator, drawn per
// fixed window; processing order is fixed. Same seed → same
// events, whatever the window length the caller's generate() calls add up to.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "evlink/core/event.hpp"
#include "evlink/sim/emulator/config.hpp"
#include "evlink/sim/emulator/emulator.hpp"
#include "evlink/sim/emulator/irradiance_source.hpp"
#include "evlink/sim/emulator/noise_field.hpp"
#include "evlink/sim/emulator/output_stage.hpp"
#include "evlink/sim/emulator/pixel_model.hpp"
#include "evlink/sim/emulator/random.hpp"

namespace evlink::sim::emulator {

/// Horizon of the sparse emulator's timing wheel (windows).
struct SparseEmulatorWheel {
  static constexpr std::int64_t kSize = 1024;
};

class SparseEmulator final : public EventEmulator {
 public:
  /// The source must outlive the emulator. Throws ConfigError on an invalid config, and on a
  /// source whose background moves (background_dynamic(): use make_emulator()).
  SparseEmulator(const EmulatorConfig& config, const IrradianceSource& source);

  /// Simulates up to t_end_us (a multiple of window_us, ≥ now()), one sink call per window.
  void generate(TimeUs t_end_us, const EventSink& sink) override;

  /// End of the simulated time so far (µs).
  [[nodiscard]] TimeUs now() const noexcept override { return now_; }
  [[nodiscard]] const EmulatorStats& stats() const noexcept override { return stats_; }
  [[nodiscard]] const PixelModel& model() const noexcept { return model_; }
  [[nodiscard]] const NoiseField& noise() const noexcept { return noise_; }
  [[nodiscard]] const EmulatorConfig& config() const noexcept override { return config_; }
  /// State of pixel (x, y) as last updated (free pixels are updated lazily; an untouched pixel
  /// reads as settled on its background at t = 0, or at its last noise event while blind).
  [[nodiscard]] PixelState pixel(std::uint16_t x, std::uint16_t y) const;
  /// Pixels that have a stored state (those the light has changed): the memory in use.
  [[nodiscard]] std::size_t stored_pixels() const noexcept { return stored_pixels_; }

 private:
  struct GridPoint {
    double t;
    std::uint32_t serial;
    bool jump;  // one-sided samples differ (a breakpoint)
  };
  struct NoiseEvent {
    double t;
    std::uint32_t index;
    std::uint32_t next;  // next noise event of the same pixel in this window
    std::uint64_t bits;  // random bits of its latency draw (and, mixed, of its thinning)
    EventKind kind;
    bool on;
    bool consumed;
    bool shared;  // another noise event hits the same pixel in this window
  };
  /// An untouched pixel made blind by a noise event at t until t_blind, past a window's end.
  struct Carry {
    std::uint32_t index;
    double t;
    double t_blind;
  };
  struct NoiseSlot {
    std::uint32_t index;
    std::uint32_t head;
  };
  /// A transmitter sample with its footprint constants precomputed (one exp per pixel).
  struct Prepared {
    double x, y;          // centre (px)
    double radius;        // support radius (px)
    double x_lo, x_hi, y_lo, y_hi;  // pixels outside [x_lo, x_hi] × [y_lo, y_hi] read exactly 0
    double amp, offset;   // Gaussian: m·F = amp·exp(−q²/2) − offset for q² < qc2
    double qc2;
    double c, s, inv_major, inv_minor;
    bool lit;             // modulation > 0
    bool gaussian;
    // Stencil: pixel (px, py) reads cells (px + ix0 + {0,1}, py + iy0 + {0,1}) with bilinear
    // weights that are the same for every pixel (the sub-pixel shift of the sample), so they
    // are computed once per sample; amp = modulation · scale.
    const float* values;
    long ix0, iy0;
    int width, height;
    double w00, w10, w01, w11;
    // Axis-aligned Gaussian (sin(angle) = 0): exp(−q²/2) = exp(−a²/2)·exp(−b²/2), tabulated per
    // column and row of the support box in factors_ (bx0, by0: first column and row), so a
    // pixel costs a product instead of an exponential.
    bool separable;
    int bx0, by0, bw, bh;
    std::size_t fx_off, fy_off;
    [[nodiscard]] double irradiance_at(int px, int py, const double* factors) const noexcept;
    [[nodiscard]] double stencil_at(int px, int py) const noexcept;
  };
  struct HeapEntry {
    double t;
    std::uint32_t index;
    std::uint32_t generation;
  };
  /// What only driven pixels need, beside the hot PixelState (24 B/px): driven pixels are
  /// contiguous under a transmitter, so these are read in runs, never at random.
  struct DriveState {
    double u_cache = 0.0;            // ln(i_cache + I_dark), exactly as PixelModel::step takes it
    float i_cache = 0.0F;            // irradiance at grid point cache_serial (lux)
    std::uint32_t cache_serial = 0;  // grid point of i_cache (0 = none); also the visit mark
    std::uint32_t drive_window = 0;  // last window in which the pixel was driven
  };

  void run_window(TimeUs w0, TimeUs w1, const EventSink& sink);
  void build_grid(double w0, double w1);
  void draw_noise(double w0, double w1);
  void drive_steps();
  void catch_up(std::uint32_t index, PixelState& s, double t);
  void apply_free_noise(double w1);
  void emit_untouched_noise(NoiseEvent& n, double w1);
  void apply_virtual_noise(std::uint32_t first, double w1);
  void run_due(double w1);
  void drive(std::uint32_t index, PixelState& s, double ta, double tb, double ia, double ib, double ua, double ub);
  void apply_noise(std::uint32_t index, PixelState& s, NoiseEvent& n, double lux, bool free);
  void schedule(std::uint32_t index, PixelState& s);
  [[nodiscard]] double irradiance(std::uint32_t index, int x, int y, const Prepared* samples) const;
  static Prepared prepare(const TransmitterSample& s) noexcept;
  void tabulate(Prepared& p);
  /// First noise event of the pixel in this window, or none.
  [[nodiscard]] std::uint32_t first_noise(std::uint32_t index) const noexcept;
  std::uint32_t& noise_head(std::uint32_t index);
  [[nodiscard]] std::uint32_t noise_slot(std::uint32_t index) const noexcept;
  void reset_noise_index(std::size_t events);
  /// The pixel's stored state (at = slot(index)), created from virtual_state() at the first call.
  PixelState& state(std::uint32_t index, std::uint32_t at);
  /// The state of a pixel without a stored one: settled on its background, blind if carried.
  [[nodiscard]] PixelState virtual_state(std::uint32_t index) const;
  void store(std::uint32_t index, const PixelState& s);
  void add_carry(std::uint32_t index, double t, double t_blind);
  void drop_carry(std::uint32_t index);
  void expire_carries(double w0);
  std::uint32_t next_serial(std::uint32_t& counter);
  void renumber_if_needed();
  void prefetch_state(std::uint32_t index) const noexcept;

  EmulatorConfig config_;
  const IrradianceSource& source_;
  Geometry geometry_;
  std::size_t tx_count_;
  std::vector<float> background_;
  PixelModel model_;
  NoiseField noise_;
  OutputStage output_;
  EmulatorStats stats_{};
  // Stored per-pixel data lies in tiles of 8 × 8 pixels (a tile of states is one 4 KiB page),
  // so that the pixels under an LED and along its path share few pages (TLB reach).
  std::uint32_t tiles_x_ = 0;
  [[nodiscard]] std::uint32_t slot(std::uint32_t x, std::uint32_t y) const noexcept {
    return (((y >> 3U) * tiles_x_ + (x >> 3U)) << 6U) | ((y & 7U) << 3U) | (x & 7U);
  }
  [[nodiscard]] std::uint32_t slot(std::uint32_t index) const noexcept {
    const std::uint32_t y = index / static_cast<std::uint32_t>(geometry_.width);
    return slot(index - y * static_cast<std::uint32_t>(geometry_.width), y);
  }
  LazyPixelArray<PixelState> states_;  // 64 B/px, one cache line each; valid where stored_
  LazyPixelArray<DriveState> drive_;   // same index; zero = never visited
  PixelBits stored_;                   // states_[i] holds pixel i's state
  PixelBits special_;                  // stored or carried: not plainly untouched
  PixelBits noisy_;                    // has a noise event in this window (then in noise_slots_)
  std::vector<NoiseSlot> noise_slots_;  // pixel → first noise event of this window (open addressing)
  std::uint32_t noise_mask_ = 0;
  int noise_shift_ = 28;
  std::vector<Carry> carries_;
  std::size_t stored_pixels_ = 0;
  TimeUs now_ = 0;

  // per-window scratch, reused
  std::vector<double> breakpoints_;
  std::vector<double> nodes_;
  std::vector<GridPoint> grid_;
  std::vector<TransmitterSample> before_;  // grid point g, transmitter j at [g · tx_count_ + j]
  std::vector<TransmitterSample> after_;
  std::vector<Prepared> before_prep_;  // same layout as before_/after_
  std::vector<Prepared> after_prep_;
  std::vector<double> factors_;  // separable Gaussian factors of before_prep_/after_prep_
  std::vector<TransmitterSample> scratch_a_, scratch_b_, scratch_m_, prev_end_;
  std::vector<std::uint32_t> driven_;
  std::vector<std::uint32_t> due_;
  std::vector<std::uint32_t> deferred_;  // lit at the last window end, not yet scheduled
  std::vector<NoiseEvent> noise_events_;
  std::vector<NoiseField::Draw> draws_;
  // Free pixels' next actions: a timing wheel of one bucket per window over the next
  // SparseEmulatorWheel::kSize windows (O(1) push and pop), and a heap for anything later.
  std::vector<std::vector<HeapEntry>> wheel_ = std::vector<std::vector<HeapEntry>>(SparseEmulatorWheel::kSize);
  std::vector<HeapEntry> overflow_;
  std::int64_t window_index_ = 0;

  SplitMix64 rng_;
  double ramp_rate_limit_;  // k_max (1/µs): a ramp of duration r is a step if k_max·r ≤ max_ramp_relaxation
  std::uint32_t window_serial_ = 0;
  std::uint32_t grid_serial_ = 0;
};

}  // namespace evlink::sim::emulator
