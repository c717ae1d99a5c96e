// The DVS pixel model: exact piecewise solution of the photoreceptor ODE and the change detector.
// Equations and sources: evlink/sim/emulator/pixel_model.hpp and docs/emulator.md.
#include "evlink/sim/emulator/pixel_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>
#include <numbers>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "evlink/sim/emulator/random.hpp"

namespace evlink::sim::emulator {
namespace {

constexpr double kTwoPiPerUs = 2.0 * std::numbers::pi * 1e-6;  // 2π × (Hz → 1/µs)
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kRootTolUs = 1e-4;  // crossing-time tolerance (0.1 ns; stamps are whole µs)

// 1 − e^{−z} for z ≥ 0. Below 0.03, where 1 − exp(−z) would lose digits, the Taylor series to
// z⁸ in Horner form: the first omitted term is z⁹/9! < 1.8·10⁻¹⁸·z, under half an ulp, so this
// is as accurate as expm1 (within rounding, ≤ 2 ulp) and several times cheaper; it is what the
// dim pixels of a dark scene (k·h ≪ 1) and the pieces of LED ramps evaluate. The coefficients
// are products, not divisions: a chain of seven divisions cost more than the exponential.
inline double one_minus_exp(double z) noexcept {
  if (z < 0.03) {
    constexpr double c2 = -1.0 / 2.0, c3 = 1.0 / 6.0, c4 = -1.0 / 24.0, c5 = 1.0 / 120.0, c6 = -1.0 / 720.0,
                     c7 = 1.0 / 5040.0, c8 = -1.0 / 40320.0;
    return z * (1.0 + z * (c2 + z * (c3 + z * (c4 + z * (c5 + z * (c6 + z * (c7 + z * c8)))))));
  }
  return 1.0 - std::exp(-z);
}

// The closed-form trajectory on one piece: V(x) = v0 + a·E(x) + s·W(x), with a = u0 − v0,
// E = 1 − e^{−kx}, W = (kx − E)/k. With k = +inf (no low-pass) V(x) = u0 + s·x.
struct Trajectory {
  double v0, u0, a, s, k, inv_k;
  bool lowpass;

  [[nodiscard]] double value(double x) const noexcept {
    if (!lowpass) return u0 + s * x;
    const double z = k * x;
    const double e = one_minus_exp(z);
    double w;  // (z − E)/k, with a series where it would cancel
    if (z < 1e-4) {
      w = x * z * (0.5 - z * (1.0 / 6.0));
    } else {
      w = (z - e) * inv_k;
    }
    return v0 + a * e + s * w;
  }
  [[nodiscard]] double slope(double x) const noexcept {
    if (!lowpass) return s;
    const double z = k * x;
    return k * a * std::exp(-z) - s * std::expm1(-z);
  }
  /// Value and slope with one transcendental.
  void value_slope(double x, double& v, double& d) const noexcept {
    const double z = k * x;
    const double e = one_minus_exp(z);
    const double w = (z < 1e-4) ? x * z * (0.5 - z * (1.0 / 6.0)) : (z - e) * inv_k;
    v = v0 + a * e + s * w;
    d = k * a * (1.0 - e) + s * e;
  }
};

// First x in [lo, hi] where the monotone trajectory reaches `level`, given f(lo) = V(lo) − level
// and f(hi) of opposite signs (f(hi) may be 0). Newton from the regula-falsi point, kept inside
// the bracket (V is convex or concave on the piece, so this converges in a few steps).
double solve_crossing(const Trajectory& tr, double level, double lo, double hi, double f_lo, double f_hi) noexcept {
  const double sign = (f_hi >= f_lo) ? 1.0 : -1.0;  // make f increasing
  double a = lo;
  double b = hi;
  double fa = sign * f_lo;
  double fb = sign * f_hi;
  double x = (fb - fa > 0.0) ? a + (b - a) * (-fa) / (fb - fa) : b;
  for (int it = 0; it < 60; ++it) {
    double v;
    double d;
    tr.value_slope(x, v, d);
    const double fx = sign * (v - level);
    if (fx >= 0.0) {
      b = x;
      fb = fx;
    } else {
      a = x;
      fa = fx;
    }
    if (b - a <= kRootTolUs || fx == 0.0) break;
    const double df = sign * d;
    double next = (df > 0.0) ? x - fx / df : 0.5 * (a + b);
    if (!(next > a && next < b)) next = (fb - fa > 0.0) ? a + (b - a) * (-fa) / (fb - fa) : 0.5 * (a + b);
    if (!(next > a && next < b)) next = 0.5 * (a + b);
    if (std::abs(next - x) <= kRootTolUs) return fx >= 0.0 ? x : next;  // Newton has converged
    x = next;
  }
  return b;
}

constexpr std::size_t kHugePage = std::size_t{2} << 20;
constexpr std::size_t kHugeFrom = std::size_t{4} << 20;

std::align_val_t pixel_array_alignment(std::size_t bytes) noexcept {
  return std::align_val_t{bytes >= kHugeFrom ? kHugePage : std::size_t{64}};
}

}  // namespace

void* allocate_pixel_array(std::size_t bytes) {
  void* p = ::operator new(bytes, pixel_array_alignment(bytes));
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  // Before the first touch, so that the pages are faulted in huge where the system allows it
  // (THP "madvise" mode); a refusal only costs speed.
  if (bytes >= kHugeFrom) (void)::madvise(p, bytes, MADV_HUGEPAGE);
#endif
  return p;
}

void free_pixel_array(void* p, std::size_t bytes) noexcept { ::operator delete(p, pixel_array_alignment(bytes)); }

void* allocate_lazy_zeroed(std::size_t bytes) {
  if (bytes == 0) return nullptr;
#if defined(__linux__)
  void* p = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) throw std::bad_alloc();
#if defined(MADV_NOHUGEPAGE)
  // A huge page would commit 2 MiB at the first write anywhere in it (THP "always" mode).
  (void)::madvise(p, bytes, MADV_NOHUGEPAGE);
#endif
  return p;
#else
  void* p = ::operator new(bytes, std::align_val_t{64});
  std::memset(p, 0, bytes);
  return p;
#endif
}

void free_lazy_zeroed(void* p, std::size_t bytes) noexcept {
  if (p == nullptr) return;
#if defined(__linux__)
  (void)::munmap(p, bytes);
#else
  ::operator delete(p, std::align_val_t{64});
  (void)bytes;
#endif
}

PixelModel::PixelModel(const EmulatorConfig& config, Geometry geometry)
    : pixel_(config.pixel),
      geometry_(geometry),
      max_log_step_(config.max_log_step),
      max_pieces_(config.max_pieces),
      k_slope_(kTwoPiPerUs * config.pixel.cutoff_ref_hz / config.pixel.cutoff_ref_lux),
      k_min_(kTwoPiPerUs * config.pixel.cutoff_min_hz),
      k_max_(kTwoPiPerUs * config.pixel.cutoff_max_hz) {
  // Inverse normal CDF by bisection on erfc, once per model.
  constexpr int kN = 4096;
  normal_quantiles_.resize(kN);
  for (int i = 0; i < kN; ++i) {
    const double p = (i + 0.5) / kN;
    double lo = -10.0;
    double hi = 10.0;
    for (int it = 0; it < 64; ++it) {
      const double mid = 0.5 * (lo + hi);
      (0.5 * std::erfc(-mid / std::numbers::sqrt2) < p ? lo : hi) = mid;
    }
    normal_quantiles_[static_cast<std::size_t>(i)] = 0.5 * (lo + hi);
  }
}

double PixelModel::table_normal(std::uint64_t bits) const noexcept {
  const double x = to_unit_open(bits) * 4096.0 - 0.5;
  if (x <= 0.0) return normal_quantiles_.front();
  if (x >= 4095.0) return normal_quantiles_.back();
  const auto i = static_cast<std::size_t>(x);
  const double f = x - static_cast<double>(i);
  return normal_quantiles_[i] + f * (normal_quantiles_[i + 1] - normal_quantiles_[i]);
}

double PixelModel::rate(double lux) const noexcept {
  if (!pixel_.lowpass) return kInf;
  return std::clamp(k_slope_ * (lux + pixel_.dark_lux), k_min_, k_max_);
}

double PixelModel::cutoff_hz(double lux) const noexcept {
  if (!pixel_.lowpass) return kInf;
  return rate(lux) / kTwoPiPerUs;
}

double PixelModel::mean_rate(double j0, double j1) const noexcept {
  if (!pixel_.lowpass) return kInf;
  double lo = std::min(j0, j1);
  double hi = std::max(j0, j1);
  if (hi - lo <= 1e-12 * hi) return std::clamp(k_slope_ * 0.5 * (lo + hi), k_min_, k_max_);
  // ∫ clamp(c·J, k_min, k_max) dJ over [lo, hi], split at the two clamp knees.
  const double knee_lo = k_min_ / k_slope_;
  const double knee_hi = k_max_ / k_slope_;
  double integral = 0.0;
  if (lo < knee_lo) {
    const double e = std::min(hi, knee_lo);
    integral += k_min_ * (e - lo);
    lo = e;
  }
  if (lo < hi && lo < knee_hi) {
    const double e = std::min(hi, knee_hi);
    integral += 0.5 * k_slope_ * (e * e - lo * lo);
    lo = e;
  }
  if (lo < hi) integral += k_max_ * (hi - lo);
  return integral / (std::max(j0, j1) - std::min(j0, j1));
}

double PixelModel::threshold_on(std::uint32_t index) const noexcept {
  const double th = pixel_.threshold_on + pixel_.threshold_sigma * hash_normal(pixel_.seed, kStreamThetaOn, index);
  return std::max(th, pixel_.threshold_min);
}

double PixelModel::threshold_off(std::uint32_t index) const noexcept {
  const double th = pixel_.threshold_off + pixel_.threshold_sigma * hash_normal(pixel_.seed, kStreamThetaOff, index);
  return std::max(th, pixel_.threshold_min);
}

void PixelModel::init(PixelState& s, std::uint32_t index, double bg_lux, double t_us) const noexcept {
  s = PixelState{};
  const auto bg = static_cast<double>(static_cast<float>(bg_lux));  // the emulators keep B as float
  s.u_bg = log_intensity(bg);
  s.k_bg = static_cast<float>(pixel_.lowpass ? rate(bg) : 0.0);
  s.theta_on = static_cast<float>(threshold_on(index));
  s.theta_off = static_cast<float>(threshold_off(index));
  s.v = s.u_bg;
  s.v_ref = s.u_bg;
  s.t = t_us;
}

double PixelModel::latency_us(std::uint64_t bits) const noexcept {
  double latency = pixel_.latency_us;
  if (pixel_.jitter_us > 0.0) latency += pixel_.jitter_us * table_normal(bits);
  return std::max(latency, 0.0);
}

void PixelModel::emit(PixelState& s, std::uint32_t index, double t_cross, double latency, bool on, EventKind kind,
                      RawEventBuffer& out) const {
  s.t_blind = blind_until(t_cross, latency);
  // A zero blind time leaves the comparator armed: the caller moves V_ref at once.
  s.reset_pending = s.t_blind != PixelState::kNoBlind;
  out.push_back(event_at(index, t_cross + latency, on, kind));
}

void PixelModel::emit_signal(PixelState& s, std::uint32_t index, double t_cross, bool on, RawEventBuffer& out) const {
  const double latency =
      pixel_.jitter_us > 0.0 ? latency_us(hash64(pixel_.seed, kStreamLatency, index, s.events)) : latency_us(0);
  ++s.events;
  emit(s, index, t_cross, latency, on, EventKind::kSignal, out);
}

void PixelModel::integrate_piece(PixelState& s, std::uint32_t index, const Piece& piece, RawEventBuffer& out) const {
  const double h = piece.t1 - piece.t0;
  if (h <= 0.0) return;
  const bool lowpass = pixel_.lowpass;
  Trajectory tr{};
  tr.lowpass = lowpass;
  tr.u0 = piece.u0;
  tr.s = (piece.u1 - piece.u0) / h;
  tr.k = piece.k;
  tr.inv_k = lowpass ? 1.0 / piece.k : 0.0;
  tr.v0 = lowpass ? s.v : piece.u0;
  tr.a = piece.u0 - tr.v0;

  const double th_on = static_cast<double>(s.theta_on);
  const double th_off = static_cast<double>(s.theta_off);
  double v_end;
  double slope_end;
  if (lowpass) {
    tr.value_slope(h, v_end, slope_end);
  } else {
    v_end = piece.u1;
    slope_end = tr.s;
  }
  // The single extremum of V on the piece, if inside: only when V' changes sign.
  double x_ext = -1.0;
  if (lowpass && tr.s != 0.0 && (tr.k * tr.a) * slope_end < 0.0) {
    const double r = -tr.k * tr.a / tr.s;  // e^{-k x*} = s / (s − k a)  ⇔  k x* = log1p(−k a / s)
    if (r > 0.0) {
      const double xe = std::log1p(r) / tr.k;
      if (xe > 0.0 && xe < h) x_ext = xe;
    }
  }

  double x = 0.0;
  for (;;) {
    if (s.reset_pending) {
      const double xr = s.t_blind - piece.t0;
      if (xr > h) break;  // blind through the end of the piece
      const double xs = std::max(xr, x);
      s.v_ref = tr.value(xs);
      s.reset_pending = false;
      x = xs;
    }
    const double hi = s.v_ref + th_on;
    const double lo = s.v_ref - th_off;
    double x_cross = -1.0;
    bool on = false;
    const double vx = (x == 0.0) ? tr.v0 : tr.value(x);
    if (vx >= hi || vx <= lo) {
      // Already on or past a level here: only after a jump of u with the low-pass off.
      x_cross = x;
      on = vx >= hi;
    } else {
      // Search the monotone parts of [x, h] for the first crossing.
      double a = x;
      double va = vx;
      const double splits[2] = {x_ext > x ? x_ext : h, h};
      for (double b : splits) {
        if (b <= a) continue;
        const double vb = (b == h) ? v_end : tr.value(b);
        if (vb >= hi || vb <= lo) {
          on = vb >= hi;
          const double level = on ? hi : lo;
          if (!lowpass) {
            x_cross = (level - tr.u0) / tr.s;
          } else if (tr.s == 0.0) {
            x_cross = std::log(tr.a / (piece.u0 - level)) / tr.k;
          } else {
            x_cross = solve_crossing(tr, level, a, b, va - level, vb - level);
          }
          break;
        }
        a = b;
        va = vb;
      }
    }
    if (x_cross < 0.0) break;
    x_cross = std::clamp(x_cross, x, h);
    emit_signal(s, index, piece.t0 + x_cross, on, out);
    if (!s.reset_pending) s.v_ref = on ? hi : lo;
    x = x_cross;
  }
  s.v = v_end;
  s.t = piece.t1;
}

void PixelModel::step(PixelState& s, std::uint32_t index, double t1, double i0, double i1, RawEventBuffer& out) const {
  if (t1 <= s.t) return;
  const double u0 = log_intensity(i0);
  const double u1 = (i1 == i0) ? u0 : log_intensity(i1);
  step_with_log(s, index, t1, i0, i1, u0, u1, out);
}

void PixelModel::step_with_log(PixelState& s, std::uint32_t index, double t1, double i0, double i1, double u0,
                               double u1, RawEventBuffer& out) const {
  const double t0 = s.t;
  if (t1 <= t0) return;
  // A reset computed for a free pixel no longer holds once its input changes.
  if (s.t < s.t_blind) s.reset_pending = true;
  const double j0 = i0 + pixel_.dark_lux;
  const double j1 = i1 + pixel_.dark_lux;
  const double du = u1 - u0;
  int n = 1;
  if (std::abs(du) > max_log_step_) {
    n = std::min(max_pieces_, static_cast<int>(std::ceil(std::abs(du) / max_log_step_)));
  }
  if (n == 1) {
    integrate_piece(s, index, Piece{t0, t1, u0, u1, mean_rate(j0, j1)}, out);
    return;
  }
  // Nodes uniform in u (geometric in J); J is linear in t, which places them in time.
  const double ratio = std::exp(du / n);
  double ja = j0;
  double ua = u0;
  double ta = t0;
  for (int i = 1; i <= n; ++i) {
    const double jb = (i == n) ? j1 : ja * ratio;
    const double ub = (i == n) ? u1 : u0 + du * i / n;
    const double tb = (i == n) ? t1 : t0 + (t1 - t0) * (jb - j0) / (j1 - j0);
    integrate_piece(s, index, Piece{ta, std::max(tb, ta), ua, ub, mean_rate(ja, jb)}, out);
    ja = jb;
    ua = ub;
    ta = std::max(tb, ta);
  }
  s.t = t1;
}

double PixelModel::free_value(const PixelState& s, double t) const noexcept {
  if (!pixel_.lowpass) return s.u_bg;
  if (t <= s.t) return s.v;
  // A pixel that has only ever seen its background sits exactly at u_bg (noise moves V_ref,
  // never V): the formula below would give u_bg + 0·e^{…}, so skip the exponential. This is
  // most of the array-wide noise events.
  if (s.v == s.u_bg) return s.u_bg;
  return s.u_bg + (s.v - s.u_bg) * std::exp(-static_cast<double>(s.k_bg) * (t - s.t));
}

double PixelModel::next_free_action(const PixelState& s) const noexcept {
  if (s.reset_pending) return std::max(s.t_blind, s.t);
  // Blind with the reset already computed: the comparator re-arms at t_blind with
  // V(t_blind) = V_ref, so the search starts there.
  const bool rearm = s.t < s.t_blind;
  const double t0 = rearm ? s.t_blind : s.t;
  const double v0 = rearm ? s.v_ref : s.v;
  const double hi = s.v_ref + static_cast<double>(s.theta_on);
  const double lo = s.v_ref - static_cast<double>(s.theta_off);
  const double u = s.u_bg;
  if (!pixel_.lowpass) return (u >= hi || u <= lo) ? t0 : kInf;  // V jumps to u_bg
  if (v0 >= hi || v0 <= lo) return t0;
  const double k = static_cast<double>(s.k_bg);
  if (u > hi) return t0 + std::log((u - v0) / (u - hi)) / k;
  if (u < lo) return t0 + std::log((v0 - u) / (lo - u)) / k;
  return kInf;  // V relaxes towards u inside the band: settled
}

void PixelModel::advance_free(PixelState& s, std::uint32_t index, double t_us, RawEventBuffer& out) const {
  if (t_us <= s.t) return;
  if (pixel_.lowpass && !s.reset_pending) {
    // Fast path: V moves monotonically towards u_bg, so if it is still inside the band at t_us
    // (or the pixel stays blind until then) nothing happens on the way.
    const double vt = free_value(s, t_us);
    const bool armed_inside = vt < s.v_ref + static_cast<double>(s.theta_on) &&
                              vt > s.v_ref - static_cast<double>(s.theta_off);
    if (t_us <= s.t_blind || armed_inside) {
      s.v = vt;
      s.t = t_us;
      return;
    }
  }
  for (;;) {
    const double ta = next_free_action(s);
    if (!(ta <= t_us)) break;
    if (s.reset_pending) {  // left by a driven step
      s.v = free_value(s, ta);
      s.t = std::max(s.t, ta);
      s.v_ref = s.v;
      s.reset_pending = false;
      continue;
    }
    const double hi = s.v_ref + static_cast<double>(s.theta_on);
    const double lo = s.v_ref - static_cast<double>(s.theta_off);
    bool on;
    if (!pixel_.lowpass) {
      s.v = s.u_bg;
      on = s.v >= hi;
    } else {
      // V reaches the level at ta by construction (or is already past it at ta).
      const double v_at = (s.t < s.t_blind) ? s.v_ref : free_value(s, ta);
      on = (v_at >= hi) ? true : (v_at <= lo) ? false : (s.u_bg > hi);
      s.v = (v_at >= hi || v_at <= lo) ? v_at : (on ? hi : lo);
    }
    s.t = std::max(s.t, ta);
    const double level = on ? hi : lo;
    emit_signal(s, index, ta, on, out);
    if (s.reset_pending) {
      s.v_ref = free_value(s, s.t_blind);
      s.reset_pending = false;
    } else {
      s.v_ref = level;
    }
  }
  if (t_us > s.t) {
    s.v = free_value(s, t_us);
    s.t = t_us;
  }
}

bool PixelModel::noise(PixelState& s, std::uint32_t index, EventKind kind, bool on, bool free,
                       std::uint64_t latency_bits, RawEventBuffer& out) const {
  if (s.blind()) return false;
  emit(s, index, s.t, latency_us(latency_bits), on, kind, out);
  if (!s.reset_pending) {
    s.v_ref = s.v;  // zero blind time: the reset is immediate
  } else if (free) {
    s.v_ref = free_value(s, s.t_blind);
    s.reset_pending = false;
  }
  return true;
}

}  // namespace evlink::sim::emulator
