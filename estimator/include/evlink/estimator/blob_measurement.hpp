// The GA-UKF's per-packet blob measurement: temporally weighted moments of the packet's events
// (paper eqs. (11) "weights" and (12) "meas_mod"), their eigen-decomposition into an ellipse, and
// the measurement noise that goes with them.
//
//   w_j  = exp(−β (t_k − t_j)),   ŵ_j = w_j / Σ_i w_i                       (t_k = packet end)
//   μ_z  = Σ_j ŵ_j r_j,           C_e = Σ_j ŵ_j (r_j − μ_z)(r_j − μ_z)^T     (eq. 11, normalised)
//   C_e  = R(θ) diag(l_1, l_2) R(θ)^T,  l_1 >= l_2 >= floor,  λ_i = sqrt(l_i),  θ of the major axis
//   z_k  = [x_blob, y_blob, λ_1, λ_2, θ]                                     (eq. 12)
//
// Scale: λ_i is the standard deviation of the event positions along axis i (a 1-sigma semi-axis,
// the same convention as the AEB tracker's λ), not the radius of the lit disc.
//
// Time of the centroid: μ_z is the blob centre at the weighted mean event time
// t̄ = t_k − τ̄ with τ̄ = Σ_j ŵ_j (t_k − t_j), not at t_k; a tracker that places z at t_k lags by v·τ̄
// (up to 20 px at 10 000 px/s in a 4 ms packet), so τ̄ is reported with the measurement.
//
// Measurement noise (for N_eff = (Σw)²/Σw² effectively independent events drawn from the blob):
//   Cov(μ_z)      = C_e / N_eff                    (+ centroid floor)
//   Var(log λ_i)  = 1 / (2 N_eff)                  (+ floor)   (Var(l̂) = 2 l²/N, Var(log λ) = Var(log l)/4)
//   Var(θ)        = l_1 l_2 / (N_eff (l_1 − l_2)²)  (clamped)  (orientation of a sample covariance)
// The orientation of a near-circular blob is unobservable; its variance is clamped to a maximum
// rather than going to infinity.
//
// Trimming: a second pass keeps only the events within d² <= trim_chi2 of the first pass's
// ellipse (C_e + floor, placed at each event's time with the gate's velocity) and measures again,
// because the few background events a wide association gate lets in dominate the second moments.
// The trimmed moments of a true Gaussian are biased by the truncation (variance × 0.984 at the
// default 11.8), far less than the noise they remove.
//
// Degenerate packets: fewer than min_events events (or N_eff below min_effective_count) give an
// invalid measurement; all events on one pixel give C_e = 0, which the eigenvalue floor
// (default 0.25 px², a half-pixel semi-axis) turns into a small valid blob; nothing is NaN.
// Cost: one pass over the packet (plus a pass over a sample of ~1024 of its events to place the
// trimming gate), O(1) work and no allocation per event; the weights come from two 256-entry
// tables of exp(−β·age) built by the constructor, so there is no exp() per event.
#pragma once

#include <array>
#include <cstddef>

#include <Eigen/Core>

#include "evlink/core/event.hpp"

namespace evlink::estimator {

/// Per-event association gate around a predicted blob. An event at r_j and time t_j is used when
/// d² = (r_j − c(t_j))^T G (r_j − c(t_j)) <= chi2, with c(t_j) = centre − velocity·(t_end − t_j)
/// (the predicted centre at the event's own time, so that a fast blob's early events are not cut).
struct EventGate {
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();          ///< predicted centre at t_end (px)
  Eigen::Vector2d velocity_px_per_s = Eigen::Vector2d::Zero();  ///< predicted velocity (px/s)
  Eigen::Matrix2d information = Eigen::Matrix2d::Identity();    ///< G, inverse gate covariance (1/px²)
  double chi2 = 16.0;                                           ///< threshold on d² (dimensionless)
};

/// Principal axes of a 2×2 covariance: C = R(θ) diag(l_major, l_minor) R(θ)^T.
struct EllipseAxes {
  double l_major = 0;  ///< larger eigenvalue (px²)
  double l_minor = 0;  ///< smaller eigenvalue (px²)
  double theta = 0;    ///< orientation of the major axis, [−π/2, π/2) (rad); 0 for a circle
};

/// Closed-form eigen-decomposition of a symmetric 2×2 matrix; eigenvalues floored at floor_px2.
[[nodiscard]] EllipseAxes ellipse_axes(const Eigen::Matrix2d& covariance, double floor_px2) noexcept;

/// One packet's blob measurement (eq. 12) and its noise model.
struct BlobMeasurement {
  TimeUs t = 0;                      ///< packet end t_k (µs)
  bool valid = false;                ///< false when the support is too small to measure
  std::size_t events_used = 0;       ///< events inside the gate
  std::size_t events_rejected = 0;   ///< events outside the gate
  double effective_count = 0;        ///< N_eff = (Σw)²/Σw²
  double mean_age_s = 0;             ///< τ̄: the centroid is the blob centre at t_k − τ̄ (s)
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();            ///< μ_z (px)
  Eigen::Matrix2d covariance_px2 = Eigen::Matrix2d::Identity();   ///< C_e, eigenvalues floored (px²)
  double semi_major_px = 1;          ///< λ_1 = sqrt(l_1) (px)
  double semi_minor_px = 1;          ///< λ_2 = sqrt(l_2) (px)
  double theta = 0;                  ///< orientation of the major axis, [−π/2, π/2) (rad)
  Eigen::Matrix2d centre_covariance_px2 = Eigen::Matrix2d::Identity();  ///< Cov(μ_z) (px²)
  double log_axis_variance = 1;      ///< Var(log λ_i) (dimensionless)
  double orientation_variance = 1;   ///< Var(θ) (rad²)
};

/// Parameters of BlobMomentEstimator.
struct BlobMomentConfig {
  /// β of eq. (11) (1/s); 0 weighs all events equally. 1000/s (a 1 ms time constant, e^-4 across a
  /// 4 ms packet) cuts the GA-UKF's error on a 10 000 px/s circle from 2.4 px (β = 0) to 0.8 px at
  /// the price of ~0.05 px more noise on slow blobs (half the events count).
  double temporal_decay_per_s = 1000.0;
  double variance_floor_px2 = 0.25;      ///< floor on the eigenvalues of C_e (px²)
  /// Factor on the weight of OFF events, [0, 1]; 1 as in the paper. A moving LED seen by pixels
  /// of limited bandwidth fires its ON events where it is, and its OFF events along a trail that
  /// decays behind it for milliseconds (emulated EVK4 at 6000 px/s: ON centroid within 1 px of the
  /// LED, OFF centroid 39 px behind), so the pipeline measures the centre on ON events.
  double off_event_weight = 1.0;
  std::size_t min_events = 8;            ///< fewer gated events than this: no measurement
  double min_effective_count = 4.0;      ///< smaller N_eff than this: no measurement
  double trim_chi2 = 11.8;               ///< trimming pass gate on d² under C_e (χ²_2 99.73 %); +inf: off
  double centroid_variance_floor_px2 = 0.04;     ///< added to Cov(μ_z) (px²)
  double log_axis_variance_floor = 0.0025;       ///< added to Var(log λ) (model mismatch, 5 %)
  double orientation_variance_floor_rad2 = 0.01; ///< lower bound of Var(θ) (rad²)
  double orientation_variance_max_rad2 = 1.0;    ///< upper bound of Var(θ) (rad²)
};

/// Computes BlobMeasurement from a packet (eqs. 11–12, see the file comment).
class BlobMomentEstimator {
 public:
  using Config = BlobMomentConfig;

  /// Throws ConfigError naming the field when a value is out of range.
  explicit BlobMomentEstimator(const Config& config = {});

  [[nodiscard]] const Config& config() const noexcept { return config_; }

  /// Measures the blob in events (time-sorted, none later than t_end), using only the events
  /// inside gate when one is given. Throws std::out_of_range when the events are not time-sorted
  /// or one is later than t_end.
  [[nodiscard]] BlobMeasurement measure(EventSpan events, TimeUs t_end, const EventGate* gate = nullptr) const;

  /// exp(−β·age) for integer ages below kDecayTableSpan µs as coarse[age >> shift] · fine[age & mask],
  /// filled once by the constructor (older events take std::exp).
  static constexpr unsigned kDecayTableShift = 8;
  static constexpr std::size_t kDecayTableSize = std::size_t{1} << kDecayTableShift;
  static constexpr TimeUs kDecayTableSpan = TimeUs{1} << (2 * kDecayTableShift);  ///< 65 536 µs
  struct DecayTables {
    double beta_per_us = 0.0;
    std::array<double, kDecayTableSize> fine{};
    std::array<double, kDecayTableSize> coarse{};
  };

 private:
  Config config_;
  DecayTables decay_;
};

}  // namespace evlink::estimator
