// The DVS pixel model shared by the sparse and the dense emulator, solved in continuous time.
//
// Per pixel k, with irradiance I(t) (lux at the sensor plane) and J = I + I_dark:
//   (1) lin-log photoreceptor        u = ln(I + I_dark)
//       Linear in I below the dark floor I_dark, logarithmic above (the smooth form of v2e's lin_log,
//       v2ecore/emulator_utils.py; IEBCS uses ln(I + 1), src/dvs_sensor.py).
//   (2) first-order low-pass          dV/dt = k(I) · (u − V),   k = 2π f_c(I)
//       f_c(I) = clamp(f_ref · J / J_ref, f_min, f_max): the cutoff rises in proportion to the
//       photocurrent (v2e low_pass_filter: cutoff·(I+20)/275; IEBCS τ = τ_ref·1e3/(I+1)).
//   (3) change detector               ON when V − V_ref ≥ θ_on,k ; OFF when V − V_ref ≤ −θ_off,k
//       θ_on,k ~ N(θ_on, σ_θ), θ_off,k ~ N(θ_off, σ_θ), clamped ≥ θ_min, frozen per pixel (v2e _init).
//   (4) readout latency               t_stamp = t_cross + ℓ,  ℓ = max(0, L + J·n), n ~ N(0, 1)
//       (IEBCS: latency + Gaussian jitter); the stamp is floor(t_stamp) in integer µs. n is drawn
//       by a 4096-point inverse-CDF table (piecewise linear; the tails are cut at ±3.66 σ), from
//       (seed, pixel, ordinal of the pixel's signal event) for signal events and from the noise
//       draw itself for noise events (so that a noise event on an untouched pixel needs no state).
//   (5) refractory, reset at its end  the comparator is blind from t_cross until
//       t_reset = t_stamp + t_refr; then V_ref := V(t_reset)
//       (IEBCS dvs_sensor.py l.323-334; the open remark in v2e emulator.py l.830-850). Events of the
//       pixel, noise ones included, are therefore always ≥ t_refr apart.
//
// Exact solution used on one integration piece [t0, t1] on which u is affine (u0 → u1, slope s)
// and k is constant (the exact time-mean of k(I) over the piece, I being linear in t):
//   V(t0 + x) = V0 + (u0 − V0) · E(x) + s · (k x − E(x)) / k,   E(x) = 1 − exp(−k x)
// V is convex or concave on a piece (V'' = k e^{−kx} (s − k(u0 − V0))), so it has at most one
// extremum there; each monotone part is searched for the first crossing of V_ref + θ_on or
// V_ref − θ_off by bracketed Newton iteration (closed form when s = 0:
// x = ln((u0 − V0)/(u0 − c)) / k, the IEBCS formula without frames). step() cuts a step on which
// I is linear into pieces of at most `max_log_step` change of u (nodes uniform in u, geometric
// in I), which keeps the error of the affine-u and constant-k approximations at ~max_log_step²/8.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "evlink/core/event.hpp"
#include "evlink/sim/emulator/config.hpp"

namespace evlink::sim::emulator {

/// Why an event was emitted (ground-truth label carried beside the events).
enum class EventKind : std::uint8_t { kSignal = 0, kLeak = 1, kShot = 2, kHot = 3 };

/// An event before sorting: integer µs stamp, pixel, polarity, label (16 bytes).
struct RawEvent {
  TimeUs t = 0;
  std::uint16_t x = 0;
  std::uint16_t y = 0;
  std::uint8_t p = 0;
  EventKind kind = EventKind::kSignal;
};

/// Complete state of one pixel between two updates (plus its frozen parameters): exactly one
/// 64-byte cache line, aligned, because the emulators visit pixels at random (noise, due free
/// pixels) and each visit then costs one line fill. Anything only the sparse emulator's driven
/// pixels need (irradiance cache, visit marks) lives in that emulator's own side array.
struct alignas(64) PixelState {
  double v = 0.0;          ///< photoreceptor output V at time t (log units)
  double v_ref = 0.0;      ///< change-detector reference (log units)
  double t = 0.0;          ///< time of v (µs)
  double t_blind = kNoBlind;  ///< end of the blind period (µs), kNoBlind if none
  double u_bg = 0.0;       ///< ln(B + I_dark) of the static background (B rounded to float)
  float k_bg = 0.0F;       ///< low-pass rate k at the background (1/µs)
  float theta_on = 0.0F;   ///< this pixel's ON threshold (log units)
  float theta_off = 0.0F;  ///< this pixel's OFF threshold (log units)
  std::uint32_t events = 0;        ///< signal events emitted so far (keys their latency draw)
  std::uint32_t generation = 0;    ///< bumps whenever a scheduled free action becomes stale
  /// True while V_ref must still be set to V(t_blind). A free pixel's future is known, so its
  /// reset is computed at once (reset_pending = false while t < t_blind); a pixel that gets
  /// driven before t_blind sets it back to true.
  bool reset_pending = false;

  static constexpr double kNoBlind = -std::numeric_limits<double>::infinity();
  /// Comparator disabled at the pixel's current time.
  [[nodiscard]] bool blind() const noexcept { return t < t_blind; }
};
static_assert(sizeof(PixelState) == 64, "PixelState is meant to fill exactly one cache line");

/// Raw storage for the emulators' per-pixel arrays (tens of MB at 1280×720, visited at random):
/// 64-byte aligned and, from 4 MiB on, 2 MiB aligned with a transparent-huge-page hint on Linux,
/// so that a random visit costs a cache miss but rarely a TLB miss (page walk) as well. Elsewhere
/// it is a plain aligned allocation.
[[nodiscard]] void* allocate_pixel_array(std::size_t bytes);
void free_pixel_array(void* p, std::size_t bytes) noexcept;

template <class T>
struct PixelArrayAllocator {
  using value_type = T;
  PixelArrayAllocator() noexcept = default;
  template <class U>
  explicit PixelArrayAllocator(const PixelArrayAllocator<U>& /*other*/) noexcept {}
  [[nodiscard]] T* allocate(std::size_t n) { return static_cast<T*>(allocate_pixel_array(n * sizeof(T))); }
  void deallocate(T* p, std::size_t n) noexcept { free_pixel_array(p, n * sizeof(T)); }
  template <class U>
  bool operator==(const PixelArrayAllocator<U>& /*other*/) const noexcept { return true; }
};
static_assert(alignof(std::max_align_t) <= 64);

/// A per-pixel array (see PixelArrayAllocator).
template <class T>
using PixelArray = std::vector<T, PixelArrayAllocator<T>>;

/// Zero-filled, 64-byte aligned memory whose pages the system commits only when first written
/// (an anonymous mapping on Linux, without transparent huge pages so that the unit of commitment
/// stays 4 KiB; a zeroed allocation elsewhere). For per-pixel arrays of which a run touches only
/// the part under the transmitters' paths.
[[nodiscard]] void* allocate_lazy_zeroed(std::size_t bytes);
void free_lazy_zeroed(void* p, std::size_t bytes) noexcept;

/// A fixed-size per-pixel array in lazily committed zeroed memory (see allocate_lazy_zeroed): an
/// element never written costs no memory. T must be an implicit-lifetime type for which zero
/// bytes are a valid value, or whose untouched elements are never read.
template <class T>
class LazyPixelArray {
  static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_destructible_v<T>);
  static_assert(alignof(T) <= 64);

 public:
  LazyPixelArray() = default;
  explicit LazyPixelArray(std::size_t n)
      : data_(static_cast<T*>(allocate_lazy_zeroed(n * sizeof(T)))), size_(n) {}
  ~LazyPixelArray() { free_lazy_zeroed(data_, size_ * sizeof(T)); }
  LazyPixelArray(const LazyPixelArray&) = delete;
  LazyPixelArray& operator=(const LazyPixelArray&) = delete;
  LazyPixelArray(LazyPixelArray&& o) noexcept : data_(o.data_), size_(o.size_) {
    o.data_ = nullptr;
    o.size_ = 0;
  }
  LazyPixelArray& operator=(LazyPixelArray&& o) noexcept {
    std::swap(data_, o.data_);
    std::swap(size_, o.size_);
    return *this;
  }
  [[nodiscard]] T& operator[](std::size_t i) noexcept { return data_[i]; }
  [[nodiscard]] const T& operator[](std::size_t i) const noexcept { return data_[i]; }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] T* begin() noexcept { return data_; }
  [[nodiscard]] T* end() noexcept { return data_ + size_; }

 private:
  T* data_ = nullptr;
  std::size_t size_ = 0;
};

/// One bit per pixel.
class PixelBits {
 public:
  explicit PixelBits(std::size_t n = 0) : words_((n + 63) / 64, 0) {}
  [[nodiscard]] bool test(std::uint32_t i) const noexcept { return ((words_[i >> 6] >> (i & 63U)) & 1U) != 0; }
  void set(std::uint32_t i) noexcept { words_[i >> 6] |= std::uint64_t{1} << (i & 63U); }
  void reset(std::uint32_t i) noexcept { words_[i >> 6] &= ~(std::uint64_t{1} << (i & 63U)); }

 private:
  std::vector<std::uint64_t> words_;
};

/// Collects emitted events (a reusable buffer; no allocation once warmed up).
using RawEventBuffer = std::vector<RawEvent>;

/// The pixel equations (1)-(5) and their exact piecewise solution. Stateless apart from the
/// configuration; all per-pixel state lives in PixelState.
class PixelModel {
 public:
  /// Counter-based random streams (see random.hpp).
  enum Stream : std::uint64_t {
    kStreamThetaOn = 1, kStreamThetaOff = 2, kStreamLeak = 3, kStreamShot = 4, kStreamHot = 5,
    kStreamLatency = 6, kStreamThinning = 7, kStreamDenseNoise = 8, kStreamKeyframeNoise = 9
  };

  PixelModel(const EmulatorConfig& config, Geometry geometry);

  [[nodiscard]] const PixelConfig& config() const noexcept { return pixel_; }
  [[nodiscard]] Geometry geometry() const noexcept { return geometry_; }
  [[nodiscard]] std::uint64_t seed() const noexcept { return pixel_.seed; }

  /// u = ln(I + I_dark).
  [[nodiscard]] double log_intensity(double lux) const noexcept { return std::log(lux + pixel_.dark_lux); }
  /// k = 2π f_c(I) (1/µs); +inf when the low-pass is off.
  [[nodiscard]] double rate(double lux) const noexcept;
  /// Time-mean of k over a step on which J = I + I_dark goes linearly from j0 to j1 (1/µs).
  [[nodiscard]] double mean_rate(double j0, double j1) const noexcept;
  /// Cutoff frequency f_c(I) (Hz).
  [[nodiscard]] double cutoff_hz(double lux) const noexcept;

  /// This pixel's frozen thresholds (log units), drawn from the seed and the pixel index.
  [[nodiscard]] double threshold_on(std::uint32_t index) const noexcept;
  [[nodiscard]] double threshold_off(std::uint32_t index) const noexcept;

  /// Sets up pixel `index` at time t_us, settled on its background (V = V_ref = u_bg).
  void init(PixelState& s, std::uint32_t index, double bg_lux, double t_us) const noexcept;

  /// Advances the pixel from s.t to t1 on a step where its irradiance goes linearly from i0 to
  /// i1 (lux), emitting the signal events it fires. Precondition: s.t ≤ t1.
  void step(PixelState& s, std::uint32_t index, double t1, double i0, double i1, RawEventBuffer& out) const;
  /// The same with u0 = log_intensity(i0) and u1 = log_intensity(i1) given (bit for bit what
  /// step() computes): a caller that integrates a pixel over consecutive steps reuses the end
  /// of one as the start of the next and saves a logarithm per step.
  void step_with_log(PixelState& s, std::uint32_t index, double t1, double i0, double i1, double u0, double u1,
                     RawEventBuffer& out) const;

  /// Time of the next thing the pixel does on its own under its constant background
  /// (reset at the end of a blind period, or a threshold crossing); +inf if it is settled.
  [[nodiscard]] double next_free_action(const PixelState& s) const noexcept;
  /// Advances the pixel under its constant background up to t_us, performing every action on
  /// the way (exact: closed form). Precondition: s.t ≤ t_us.
  void advance_free(PixelState& s, std::uint32_t index, double t_us, RawEventBuffer& out) const;

  /// A noise event of the given kind hits the pixel at s.t. Returns false (and emits nothing)
  /// when the pixel is blind. `free`: the pixel's input stays at its background until the end of
  /// the blind period (lets the reset be computed at once). latency_bits: the 64 random bits of
  /// this event's latency draw (see latency_us()).
  bool noise(PixelState& s, std::uint32_t index, EventKind kind, bool on, bool free, std::uint64_t latency_bits,
             RawEventBuffer& out) const;

  /// ℓ = max(0, L + J·n) of equation (4), n the normal quantile of 64 random bits (µs).
  [[nodiscard]] double latency_us(std::uint64_t bits) const noexcept;
  /// End of the blind period of an event crossed at t_cross with latency ℓ: t_cross + ℓ + t_refr,
  /// or PixelState::kNoBlind when that is not after t_cross (zero blind time) (µs).
  [[nodiscard]] double blind_until(double t_cross, double latency) const noexcept {
    const double t_end = t_cross + latency + pixel_.refractory_us;
    return t_end > t_cross ? t_end : PixelState::kNoBlind;
  }
  /// The event of pixel `index` stamped floor(t_stamp).
  [[nodiscard]] RawEvent event_at(std::uint32_t index, double t_stamp, bool on, EventKind kind) const noexcept {
    const std::uint32_t row = index / geometry_.width;
    return RawEvent{static_cast<TimeUs>(std::floor(t_stamp)), static_cast<std::uint16_t>(index - row * geometry_.width),
                    static_cast<std::uint16_t>(row), static_cast<std::uint8_t>(on ? 1 : 0), kind};
  }

 private:
  struct Piece {
    double t0, t1, u0, u1, k;
  };
  void integrate_piece(PixelState& s, std::uint32_t index, const Piece& piece, RawEventBuffer& out) const;
  void emit(PixelState& s, std::uint32_t index, double t_cross, double latency, bool on, EventKind kind,
            RawEventBuffer& out) const;
  /// Emits a signal event (latency keyed by the pixel's signal ordinal).
  void emit_signal(PixelState& s, std::uint32_t index, double t_cross, bool on, RawEventBuffer& out) const;
  /// V(t) of a free pixel (constant input u_bg) from its state at s.t.
  [[nodiscard]] double free_value(const PixelState& s, double t) const noexcept;

  [[nodiscard]] double table_normal(std::uint64_t bits) const noexcept;

  PixelConfig pixel_;
  Geometry geometry_;
  std::vector<double> normal_quantiles_;  // Φ⁻¹((i + ½)/4096), i = 0..4095
  double max_log_step_;
  int max_pieces_;
  double k_slope_;  // k per lux of J (1/µs/lux)
  double k_min_;    // 1/µs
  double k_max_;    // 1/µs
};

}  // namespace evlink::sim::emulator
