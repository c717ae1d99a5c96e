// Per-event EKF blob tracker: the baseline of Wang, Molloy, van Goor and Mahony, "Asynchronous
// Event Blob (AEB) tracker" (T-RO 2024), re-implemented from the equations in
// research/algorithms.md §2 (the upstream code is not licensed for copying).
//
// State (10), in the AEB order:  x = [p_x, p_y, v_x, v_y, λ_1, λ_2, θ, q, d_x, d_y]
//   λ_i the blob's standard deviations along its axes (px), θ its orientation, q = dθ/dt, and d the
//   offset of the ON-event centre (p + d) from the OFF-event centre (p − d).
//
// Event likelihood:  e | x, σ ~ N(p + σ d, Σ),  Σ^(1/2) = R(θ) A^-1 R(θ)^T,  A = diag(1/λ_1, 1/λ_2),
// σ = +1 for ON, −1 for OFF.
//
// Measurements per event (measured value [0, 0, 2N], noise diag(1, 1, 4N)):
//   y = R A R^T ẽ,  ẽ = e − p − σ d                      (whitened residual, ~ N(0, I_2))
//   s = Σ_{j ∈ ring} ||A u_j||²,  u_j = R(θ_j)^T ẽ_j       (shape statistic over the N − 1 previous events)
// As upstream, the ring holds the N − 1 events before the current one while the target and its
// variance count N (the χ²_2N mean and variance). research/algorithms.md calls this a shrink bias,
// but it is what makes λ settle on the blob's σ: the y rows always push λ up (by P u_i²/λ_i³ per
// event), and balancing that against the s row gives λ ≈ 1.01 σ at N = 10 this way, whereas N
// terms against 2N would settle at λ = σ/sqrt(1 − 2/N) ≈ 1.12 σ. While the ring fills, N counts
// the events seen (n buffered + the current one). u_j keeps p_j, θ_j and d_j of the time event j
// arrived, and s uses the current λ.
//
// Jacobians (Ω = [[0, −1], [1, 0]], u = R^T ẽ):
//   ∂y/∂p = −R A R^T,  ∂y/∂d = −σ R A R^T,  ∂y/∂λ_i = −R e_i u_i / λ_i²,
//   ∂y/∂θ = R (Ω A − A Ω) R^T ẽ = (1/λ_1 − 1/λ_2) R [u_2, u_1]^T,
//   ∂s/∂λ_i = −2 Σ_j u_{j,i}² / λ_i³,   all other entries 0.
//
// Process model per event, Δt = time since the previous associated event (s):
//   F = I_10 with F(p_x, v_x) = F(p_y, v_y) = F(θ, q) = Δt,   x ← F x,   P ← F P F^T + Q Δt
// (F P F^T applied as three row and three column updates: F is the identity plus three entries).
// Update: the standard EKF with S = C P C^T + R_m, K = P C^T S^-1 (LDLT), P ← (I − K C) P.
//
// Association: an event is used when it lies within the gate radius of the predicted centre
// p + v Δt (upstream gates on the last posterior; predicting is the fair choice for a blob that
// moves tens of pixels between LED edges). Once P(p_x, p_x) and P(p_y, p_y) fall below 3 px², the
// radius adapts once per packet: r ← g r + (1 − g) 2.5 max(λ), g = exp(−1.4 Δt_s), r >= base.
// Defaults for P0 and Q are the AEB "car" configuration (1280×720, headlights: closest to an LED).
// λ is clamped at min_axis_px after each update (as AEMOT does at 1 px).
// Optional input policy (Config::on_events_only, off by default, on in the pipeline): OFF events
// are not associated at all (see docs/estimator_math.md, "EKF baseline: differences from AEB").
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include <Eigen/Core>

#include "evlink/core/event.hpp"
#include "evlink/estimator/tracker.hpp"

namespace evlink::estimator {

inline constexpr int kEkfStateDim = 10;
inline constexpr std::size_t kEkfMaxRingLength = 64;

/// Parameters of EkfTracker.
struct EkfTrackerConfig {
  /// P0 diagonal (px², px²/s², px², rad², rad²/s², px²), AEB "car".
  std::array<double, kEkfStateDim> initial_variance{10, 10, 500, 500, 5, 5, 0.5, 2, 50, 50};
  /// Q diagonal, continuous-time intensities (the units of P0 per second), AEB "car".
  std::array<double, kEkfStateDim> process_noise{200, 200, 1000, 1000, 1, 1, 0.005, 0.01, 5, 5};
  std::size_t ring_length = 10;     ///< N of the shape statistic (2..kEkfMaxRingLength; N − 1 buffered)
  double base_gate_px = 10.0;       ///< association radius and its floor (px)
  bool adaptive_gate = true;        ///< adapt the radius to the blob size (see file comment)
  double gate_adapt_rate_per_s = 1.4;   ///< g = exp(−rate Δt) (1/s)
  double gate_axis_factor = 2.5;        ///< target radius in units of max(λ) (dimensionless)
  double gate_adapt_position_variance_px2 = 3.0;  ///< adapt only below this P(p, p) (px²)
  bool gate_on_prediction = true;   ///< gate around p + v Δt (true) or the last posterior p
  double min_axis_px = 0.5;         ///< λ clamp after each update (px)
  /// Input policy, not part of AEB (false = faithful): take ON events only. A moving LED seen by
  /// pixels of limited bandwidth fires its ON events where it is and its OFF events along a trail
  /// that relaxes behind it for milliseconds (BlobMomentConfig::off_event_weight); the offset d
  /// of the model is a constant displacement and cannot absorb a trail tens of pixels long, so the
  /// trail drags a per-event tracker. With ON events only d is unobservable and is held at 0 (zero
  /// P0 and Q), so p is the ON centre; the pipeline turns this on (tracked_ekf_defaults), as it
  /// does for the UKFs.
  bool on_events_only = false;
  int max_unsupported_packets = 50; ///< lost() after this many packets in a row without an event
  double max_position_std_px = 30.0;  ///< lost() when the position std exceeds this (px)

  /// The defaults: AEB "car" (1280×720 headlights; P0 v = 500 px²/s², Q v = 1000 px²/s³).
  [[nodiscard]] static EkfTrackerConfig car() { return EkfTrackerConfig{}; }
  /// AEB "spin-dot" (> 11 000 px/s): P0 = (100, 100, 1e4, 1e4, 10, 10, 0.5, 2, 50, 50),
  /// Q = (1000, 1000, 2e7, 2e7, 0.01, 0.01, 0.008, 0.01, 5, 5); its 60 px gate is not copied
  /// (the gate here is centred on the prediction).
  [[nodiscard]] static EkfTrackerConfig spin_dot() {
    EkfTrackerConfig c;
    c.initial_variance = {100, 100, 1e4, 1e4, 10, 10, 0.5, 2, 50, 50};
    c.process_noise = {1000, 1000, 2e7, 2e7, 0.01, 0.01, 0.008, 0.01, 5, 5};
    return c;
  }
};

/// The per-event AEB EKF baseline; see the file comment.
class EkfTracker final : public Tracker {
 public:
  static constexpr int kDim = kEkfStateDim;
  static constexpr std::size_t kMaxRingLength = kEkfMaxRingLength;
  using State = Eigen::Matrix<double, kDim, 1>;
  using Covariance = Eigen::Matrix<double, kDim, kDim>;
  using ResidualJacobian = Eigen::Matrix<double, 2, kDim>;
  using ShapeJacobian = Eigen::Matrix<double, 1, kDim>;

  /// Indices into the state.
  enum Index : int { kPx = 0, kPy, kVx, kVy, kLambda1, kLambda2, kTheta, kRate, kDx, kDy };

  using Config = EkfTrackerConfig;

  /// Throws ConfigError naming the field when the configuration is invalid.
  explicit EkfTracker(const Config& config = {});

  [[nodiscard]] std::string_view name() const noexcept override { return "ekf"; }
  void reset(const BlobEstimate& initial) override;
  /// Runs the per-event predict/update loop over the packet.
  void accept(EventSpan packet, TimeUs t_end) override;
  /// The posterior at the last event, extrapolated to the end of the last packet.
  [[nodiscard]] BlobEstimate estimate() const noexcept override;
  [[nodiscard]] BlobEstimate predict(TimeUs t) const noexcept override;
  [[nodiscard]] bool lost() const noexcept override;

  [[nodiscard]] const Config& config() const noexcept { return config_; }
  [[nodiscard]] const TrackerStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const State& state() const noexcept { return x_; }
  [[nodiscard]] const Covariance& covariance() const noexcept { return P_; }
  /// Current association radius (px).
  [[nodiscard]] double gate_px() const noexcept { return gate_px_; }

  /// Whitened residual y = R A R^T (e − p − σ d) of an event at e (px) with signed polarity
  /// sigma (±1), optionally ∂y/∂x and u = R^T (e − p − σ d).
  [[nodiscard]] static Eigen::Vector2d whitened_residual(const State& x, const Eigen::Vector2d& e, int sigma,
                                                         ResidualJacobian* J = nullptr,
                                                         Eigen::Vector2d* u = nullptr) noexcept;
  /// Shape statistic s = Σ_j ||A u_j||² over the buffered u_j, and optionally ∂s/∂x.
  [[nodiscard]] static double shape_statistic(const State& x, std::span<const Eigen::Vector2d> u,
                                              ShapeJacobian* J = nullptr) noexcept;
  /// F x for a time step dt (s): constant velocity and constant rotation rate.
  [[nodiscard]] static State propagate(const State& x, double dt_s) noexcept;

 private:
  void process_event(const Event& e);

  Config config_;
  State x_ = State::Zero();
  Covariance P_ = Covariance::Identity();
  State q_diag_ = State::Zero();
  TimeUs t_event_ = 0;  // time of the last processed event (the state's time)
  TimeUs t_end_ = 0;    // end of the last packet (the estimate's time)
  TimeUs t_gate_ = 0;   // time the gate radius was last adapted
  double gate_px_ = 10.0;
  std::array<Eigen::Vector2d, kMaxRingLength> ring_{};
  std::size_t ring_head_ = 0;
  std::size_t ring_count_ = 0;
  bool initialised_ = false;
  bool failed_ = false;
  int unsupported_ = 0;
  TrackerStats stats_{};
};

}  // namespace evlink::estimator
