// Geometry-Aware Unscented Kalman Filter (GA-UKF) blob tracker, after Dhillon et al. (the seed
// paper, sections "Geometry-Aware Unscented Kalman Filter" and "GA-UKF Implementation").
//
// State (eq. (8), gaukf_state_vector), a point of R^6 × S^1 × R with tangent dimension 8:
//   x = [x, y, v_x, v_y, μ_1, μ_2, θ, ω],   μ_i = log λ_i  (λ_i semi-axes, px; θ rad; ω rad/s)
//
// Process model (eq. (10), proc_mod), per packet with Δt = t_k − t_{k−1}:
//   x ← x + v_x Δt,   y ← y + v_y Δt,   v ← v,
//   μ_i ← μ_i + δλ_minor,   δλ_minor = log(λ_minor,k−1 / λ_minor,k−2)         (eq. (9), motion_inc)
//   θ ← atan2(sin(θ + ω Δt), cos(θ + ω Δt)),   ω ← ω,   plus q_k ~ N(0, Q(Δt)).
// δλ_minor comes from the minor axes of the two previous posteriors and is added to both axes, as
// printed; Config scales it (minor_axis_trend_gain) and clamps it (minor_axis_trend_limit), and it
// is 0 unless both previous packets were measurement updates (otherwise a predict-only stretch
// would keep re-applying the last trend). Q(Δt) is a white-acceleration model on (p, v) and on
// (θ, ω) plus random walks on μ_i and θ (architecture.md §5 recipe: Q(dt)).
//
// Measurement (eqs. (11)–(12), weights / meas_mod) from BlobMomentEstimator, with the axes in
// log space (Algorithm 1, step 2):
//   z = [x_blob, y_blob, log λ_1, log λ_2, θ],
//   h(x) = [x − v_x τ̄, y − v_y τ̄, μ_1, μ_2, θ]
// where τ̄ is the weighted mean event age of the packet: the weighted centroid is the centre at
// t_k − τ̄, not at t_k (Config::centroid_time_correction; off gives h = [x, y, μ_1, μ_2, θ]).
// R is the moment estimator's noise model (effective sample size N_eff).
//
// Update (eq. (13), lambda_update): x⁺ = plus(x⁻, K ν), ν = minus_z(z, ẑ), so that
//   λ_j⁺ = exp(log λ_j⁻ + K_λj ν),   θ⁺ = wrap(θ⁻ + K_θ ν),   Euclidean parts additive.
//
// UKF variant: the classic scaled UKF (Julier & Uhlmann; Wan & van der Merwe) run in the tangent
// space through plus/minus (architecture.md §5): sigma points plus(x̂, ±γ L_i) from the Cholesky
// factor L of P, the predicted mean as the iterative weighted mean on the manifold (manifold.hpp;
// safe with the negative central weight), deviations minus(Y_i, μ), sigma points redrawn from
// (μ, P⁻) for the update, the measurement mean on the measurement manifold, wrapped innovation,
// K by LDLT, P⁺ = P⁻ − K C^T symmetrised. Defaults α = 0.5, β = 2, κ = 0 (γ = √2 for n = 8):
// α = 1e-3 would make the central weight ≈ −1e6 and cancel digits.
//
// Orientation: the ellipse is unchanged by θ → θ + π and by (λ_1, λ_2, θ) → (λ_2, λ_1, θ + π/2).
// With Config::axial_orientation (default) θ lives on S^1 with period π in the state and the
// measurement, and the measurement is given the labelling of its axes that is nearest (in
// Mahalanobis distance) to the prediction; without it θ wraps with period 2π as printed, and the
// measured θ (major axis, [−π/2, π/2)) jumps by π whenever the blob's orientation crosses ±π/2 or
// a near-circular blob's axes trade places. The variance of θ is capped so that the sigma points
// stay within half a period of the mean (otherwise the wrap folds them back and P shrinks).
//
// Gating: a packet whose centre innovation has ν_p^T S_pp^-1 ν_p > gate_chi2 (χ²_2) is not used
// (counted in stats().gated). The shape components do not gate: a few noise events inside the
// association gate move the second moments far more than their sampling noise. Per event,
// BlobMomentEstimator uses only the events inside an EventGate built from the predicted centre,
// velocity, shape and position covariance. lost() after max_unsupported_packets packets in a row
// without an update, or when the position standard deviation exceeds max_position_std_px.
//
// Shape: as in the paper, the axes are those of the packet's event cloud, so a fast blob's major
// axis includes its motion blur (at 10 000 px/s a 3 px blob measures ≈ 9 px along its motion with
// the default β); the centre is unaffected.
//
// Beyond the paper's text (each needed for the tests to pass, each documented where it is made):
// the centroid time τ̄ in h, the per-event gate and the trimming pass of BlobMomentEstimator, the
// centre-only packet gate, the axial option with axis relabelling, and the cap on Var(θ). Also
// BlobMomentConfig::off_event_weight (default 1 = the paper's equal weights; the Pipeline uses 0,
// so that the centre is that of the ON events: on emulated EVK4 data the OFF events of a moving
// LED trail it by tens of px and pulled the track 20 px behind at 3000 px/s).
#pragma once

#include <algorithm>

#include <cmath>
#include <cstdint>
#include <string_view>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "evlink/core/error.hpp"
#include "evlink/core/event.hpp"
#include "evlink/estimator/blob_measurement.hpp"
#include "evlink/estimator/blob_state.hpp"
#include "evlink/estimator/manifold.hpp"
#include "evlink/estimator/tracker.hpp"

namespace evlink::estimator {

/// Parameters of the scaled unscented transform.
struct SigmaPointConfig {
  double alpha = 0.5;  ///< spread of the sigma points (0, 1]
  double beta = 2.0;   ///< prior-distribution term (2 is optimal for a Gaussian), >= 0
  double kappa = 0.0;  ///< secondary scaling; n + κ must be > 0
};

/// The unscented Kalman filter's predict and update for a state on a manifold with tangent
/// dimension N and a measurement on a manifold with tangent dimension M (see the file comment).
/// The manifolds are policies with plus(x, d) and minus(y, x) (e.g. RnS1Manifold); the process and
/// measurement functions are callables State → State and State → Measurement. Factored out of
/// GaUkf so that it can be checked against a linear Kalman filter on a linear-Gaussian model.
template <int N, int M>
class UnscentedCore {
 public:
  static constexpr int kSigmaCount = 2 * N + 1;
  using State = Eigen::Matrix<double, N, 1>;
  using Covariance = Eigen::Matrix<double, N, N>;
  using Measurement = Eigen::Matrix<double, M, 1>;
  using MeasurementCovariance = Eigen::Matrix<double, M, M>;
  using CrossCovariance = Eigen::Matrix<double, N, M>;
  using SigmaStates = Eigen::Matrix<double, N, kSigmaCount>;
  using SigmaMeasurements = Eigen::Matrix<double, M, kSigmaCount>;
  using Weights = Eigen::Matrix<double, kSigmaCount, 1>;

  /// Predicted measurement with its innovation covariance S (factored) and the state–measurement
  /// cross-covariance C.
  struct MeasurementPrediction {
    Measurement z_hat = Measurement::Zero();
    MeasurementCovariance S = MeasurementCovariance::Identity();
    CrossCovariance C = CrossCovariance::Zero();
    Eigen::LDLT<MeasurementCovariance> S_ldlt;
  };

  /// Throws ConfigError for α <= 0 or > 1, β < 0, or n + κ <= 0.
  explicit UnscentedCore(const SigmaPointConfig& config = {}) {
    require(std::isfinite(config.alpha) && config.alpha > 0.0 && config.alpha <= 1.0, "sigma_points.alpha",
            "must be in (0, 1] (dimensionless)");
    require(std::isfinite(config.beta) && config.beta >= 0.0, "sigma_points.beta", "must be >= 0 (dimensionless)");
    require(std::isfinite(config.kappa) && N + config.kappa > 0.0, "sigma_points.kappa",
            "must make n + kappa > 0 (dimensionless)");
    const double n = N;
    const double lambda = config.alpha * config.alpha * (n + config.kappa) - n;
    gamma_ = std::sqrt(n + lambda);
    wm_.setConstant(0.5 / (n + lambda));
    wc_ = wm_;
    wm_(0) = lambda / (n + lambda);
    wc_(0) = wm_(0) + (1.0 - config.alpha * config.alpha + config.beta);
  }

  [[nodiscard]] double gamma() const noexcept { return gamma_; }
  [[nodiscard]] const Weights& mean_weights() const noexcept { return wm_; }
  [[nodiscard]] const Weights& covariance_weights() const noexcept { return wc_; }

  /// Sigma points plus(x, 0), plus(x, ±γ L_i) with L the Cholesky factor of P. Returns false when
  /// P is not positive definite (even after a relative jitter of 1e-12).
  template <class Space>
  [[nodiscard]] bool sigma_points(const Space& space, const State& x, const Covariance& P,
                                  SigmaStates& out) const noexcept {
    Eigen::LLT<Covariance> llt(P);
    if (llt.info() != Eigen::Success) {
      const double jitter = 1e-12 * (P.diagonal().cwiseAbs().maxCoeff() + 1e-300);
      llt.compute(P + jitter * Covariance::Identity());
      if (llt.info() != Eigen::Success) return false;
    }
    const Covariance L = llt.matrixL();
    out.col(0) = x;
    for (int i = 0; i < N; ++i) {
      const State d = gamma_ * L.col(i);
      out.col(1 + i) = space.plus(x, d);
      out.col(1 + N + i) = space.plus(x, -d);
    }
    return true;
  }

  /// Propagates (x, P) through f and adds Q. Returns false (x, P unchanged) on a numerical failure.
  template <class Space, class Process>
  [[nodiscard]] bool predict(const Space& space, const Process& f, const Covariance& Q, State& x,
                             Covariance& P) const {
    SigmaStates X;
    if (!sigma_points(space, x, P, X)) return false;
    SigmaStates Y;
    for (int i = 0; i < kSigmaCount; ++i) {
      const State xi = X.col(i);
      Y.col(i) = f(xi);
    }
    const State y0 = Y.col(0);
    const State mu = weighted_mean(space, Y, wm_, y0);
    Covariance Pn = Q;
    for (int i = 0; i < kSigmaCount; ++i) {
      const State yi = Y.col(i);
      const State d = space.minus(yi, mu);
      Pn.noalias() += wc_(i) * (d * d.transpose());
    }
    if (!Pn.allFinite() || !mu.allFinite()) return false;
    x = mu;
    P = 0.5 * (Pn + Pn.transpose());
    return true;
  }

  /// Sigma points of (x, P) through h: ẑ on the measurement manifold, S = Σ wc e e^T + R and
  /// C = Σ wc minus(X_i, x) e^T. Returns false when P or S is not positive definite.
  template <class Space, class MeasurementSpace, class Observe>
  [[nodiscard]] bool predict_measurement(const Space& space, const MeasurementSpace& mspace, const Observe& h,
                                         const State& x, const Covariance& P, const MeasurementCovariance& R,
                                         MeasurementPrediction& out) const {
    SigmaStates X;
    if (!sigma_points(space, x, P, X)) return false;
    SigmaMeasurements Z;
    for (int i = 0; i < kSigmaCount; ++i) {
      const State xi = X.col(i);
      Z.col(i) = h(xi);
    }
    const Measurement z0 = Z.col(0);
    out.z_hat = weighted_mean(mspace, Z, wm_, z0);
    out.S = R;
    out.C.setZero();
    for (int i = 0; i < kSigmaCount; ++i) {
      const Measurement zi = Z.col(i);
      const State xi = X.col(i);
      const Measurement e = mspace.minus(zi, out.z_hat);
      const State d = space.minus(xi, x);
      out.S.noalias() += wc_(i) * (e * e.transpose());
      out.C.noalias() += wc_(i) * (d * e.transpose());
    }
    out.S = 0.5 * (out.S + out.S.transpose());
    if (!out.S.allFinite() || !out.C.allFinite()) return false;
    out.S_ldlt.compute(out.S);
    return out.S_ldlt.info() == Eigen::Success && out.S_ldlt.isPositive() &&
           (out.S_ldlt.vectorD().array() > 0.0).all();
  }

  /// ν^T S^-1 ν for an innovation ν = minus_z(z, ẑ).
  [[nodiscard]] static double mahalanobis_squared(const MeasurementPrediction& pred, const Measurement& nu) {
    const Measurement s_inv_nu = pred.S_ldlt.solve(nu);
    return nu.dot(s_inv_nu);
  }

  /// x ← plus(x, K ν), P ← P − K C^T (symmetrised), K = C S^-1.
  template <class Space>
  static void correct(const Space& space, const MeasurementPrediction& pred, const Measurement& nu, State& x,
                      Covariance& P) {
    // K^T = S^-1 C^T, so that the gain never needs S^-1 itself.
    const Eigen::Matrix<double, M, N> Ct = pred.C.transpose();
    Eigen::Matrix<double, M, N> Kt;
    for (int j = 0; j < N; ++j) {
      const Measurement column = Ct.col(j);
      Kt.col(j) = pred.S_ldlt.solve(column);
    }
    const State dx = Kt.transpose() * nu;
    x = space.plus(x, dx);
    const Covariance Pn = P - Kt.transpose() * Ct;
    P = 0.5 * (Pn + Pn.transpose());
  }

 private:
  double gamma_ = 1.0;
  Weights wm_ = Weights::Zero();
  Weights wc_ = Weights::Zero();
};

using BlobUnscentedCore = UnscentedCore<kBlobStateDim, kBlobMeasurementDim>;

/// Configuration shared by GaUkf and its ablation EuclideanUkf.
struct BlobUkfConfig {
  BlobMomentEstimator::Config measurement{};  ///< per-packet moments (β, floors, noise model)
  SigmaPointConfig sigma_points{};            ///< α, β, κ of the unscented transform
  bool axial_orientation = true;              ///< θ modulo π and axis-swap invariance (GaUkf only)
  bool centroid_time_correction = true;       ///< h places the centroid at t_k − τ̄ (see file comment)
  /// White-acceleration density on x and y (px²/s³): σ_Δv ≈ 630 px/s per 4 ms packet, enough for
  /// the 3.3e5 px/s² of a 10 000 px/s, 610 px circle; more makes the velocity noisy when coasting
  /// through packets without events.
  double acceleration_noise_psd = 1e8;
  double log_axis_noise_psd = 1.0;            ///< random walk of log λ_i (1/s)
  double orientation_noise_psd = 0.5;         ///< random walk of θ (rad²/s)
  double angular_acceleration_noise_psd = 50.0;  ///< white angular acceleration (rad²/s³)
  double minor_axis_trend_gain = 1.0;         ///< factor on δλ_minor of eq. (9); 1 as printed, 0 off
  double minor_axis_trend_limit = 0.05;       ///< clamp on |δλ_minor| per packet (log units)
  double gate_chi2 = 13.82;                   ///< packet gate on the centre innovation (χ²_2 at 99.9 %)
  double event_gate_chi2 = 11.8;              ///< per-event gate on d² (χ²_2 at 99.73 %, "3 sigma")
  double event_gate_floor_px = 1.5;           ///< standard deviation added to the event gate (px)
  double initial_position_std_px = 3.0;       ///< at reset (px); raised to initial.position_std
  double initial_velocity_std_px_per_s = 5000.0;  ///< at reset (px/s)
  double initial_log_axis_std = 0.5;          ///< at reset (log units; the EuclideanUkf uses it × λ)
  double initial_orientation_std_rad = 1.0;   ///< at reset (rad)
  double initial_angular_rate_std_rad_per_s = 2.0;  ///< at reset (rad/s)
  /// A packet whose gated events number fewer than this fraction of their running mean over the
  /// updated packets holds only background: predict, do not update. In a long dark run of the LED
  /// (a space, 0100000, keeps a 1 kbit/s LED dark for 5 ms) the gate, wide after coasting, still
  /// catches a dozen noise events, whose centroid pulled the track back (emulated disk at
  /// 6000 px/s: 8 px, and the next character lost). 0 disables.
  double min_support_fraction = 0.1;
  int max_unsupported_packets = 50;           ///< lost() after this many packets in a row without update
  double max_position_std_px = 100.0;         ///< lost() when the position std exceeds this (px)
  /// lost() when the blob's semi-major axis (1σ) exceeds this (px). An LED image is a few px; a
  /// track that left its LED and grew onto the background (a gate widened by coasting, then a
  /// packet of trail and noise: seen at 80 px on the emulated disk) would otherwise never end,
  /// and acquisition never run again.
  double max_semi_axis_px = 30.0;

  /// Throws ConfigError naming the first invalid field.
  void validate() const;
};

/// The minor axis of the two previous updated posteriors (the process model's δλ_minor trend:
/// the difference of the last two, paper eq. 9). A packet without an update breaks the chain.
class MinorAxisHistory {
 public:
  void clear() noexcept { count_ = 0; }
  void updated(double minor) noexcept {
    v_[0] = v_[1];
    v_[1] = minor;
    count_ = count_ < 2 ? count_ + 1 : 2;
  }
  /// Last minus previous, 0 without two updates in a row.
  [[nodiscard]] double delta() const noexcept { return count_ < 2 ? 0.0 : v_[1] - v_[0]; }
  [[nodiscard]] bool ready() const noexcept { return count_ >= 2; }
  [[nodiscard]] double last() const noexcept { return v_[1]; }

 private:
  double v_[2] = {0.0, 0.0};
  int count_ = 0;
};

/// Running level of the events the updates were measured on (an EMA over updated packets), for
/// BlobUkfConfig::min_support_fraction.
class SupportLevel {
 public:
  void clear() noexcept { count_ = 0; level_ = 0.0; }
  void updated(double events) noexcept {
    ++count_;
    level_ += std::max(kBeta, 1.0 / static_cast<double>(count_)) * (events - level_);
  }
  /// True when `events` is below `fraction` of the level; never before kWarmup updates, so that
  /// the burst of a transmitter appearing (or of the first packet of a stream) cannot set a level
  /// that freezes the track.
  [[nodiscard]] bool weak(double events, double fraction) const noexcept {
    return count_ >= kWarmup && events < fraction * level_;
  }
  [[nodiscard]] double level() const noexcept { return level_; }

 private:
  static constexpr double kBeta = 0.1;
  static constexpr long kWarmup = 4;
  double level_ = 0.0;
  long count_ = 0;
};

/// The GA-UKF tracker (see the file comment).
class GaUkf final : public Tracker {
 public:
  using Config = BlobUkfConfig;

  /// Throws ConfigError naming the field when the configuration is invalid.
  explicit GaUkf(const Config& config = {});

  [[nodiscard]] std::string_view name() const noexcept override { return "gaukf"; }
  void reset(const BlobEstimate& initial) override;
  void accept(EventSpan packet, TimeUs t_end) override;
  [[nodiscard]] BlobEstimate estimate() const noexcept override;
  [[nodiscard]] BlobEstimate predict(TimeUs t) const noexcept override;
  [[nodiscard]] bool lost() const noexcept override;

  [[nodiscard]] const Config& config() const noexcept { return config_; }
  [[nodiscard]] const TrackerStats& stats() const noexcept { return stats_; }
  /// State (axes as log λ) and covariance at time().
  [[nodiscard]] const BlobState& state() const noexcept { return x_; }
  [[nodiscard]] const BlobCovariance& covariance() const noexcept { return P_; }
  [[nodiscard]] TimeUs time() const noexcept { return t_; }
  /// The measurement of the last packet (valid == false when it had too little support).
  [[nodiscard]] const BlobMeasurement& last_measurement() const noexcept { return last_measurement_; }
  /// Squared Mahalanobis distance of the last packet's centre innovation (0 without a measurement).
  [[nodiscard]] double last_innovation_chi2() const noexcept { return last_chi2_; }

 private:
  [[nodiscard]] double minor_axis_trend() const noexcept;
  void cap_orientation_variance(BlobCovariance& P) const noexcept;

  Config config_;
  BlobUnscentedCore core_;
  BlobMomentEstimator measurer_;
  BlobStateManifold space_;
  BlobMeasurementManifold mspace_;
  BlobState x_ = BlobState::Zero();
  BlobCovariance P_ = BlobCovariance::Identity();
  TimeUs t_ = 0;
  bool initialised_ = false;
  bool failed_ = false;
  int unsupported_ = 0;
  MinorAxisHistory minor_history_;  // log minor axis of the two previous updated posteriors
  SupportLevel support_;            // gated events of the updated packets
  double last_chi2_ = 0.0;
  BlobMeasurement last_measurement_{};
  TrackerStats stats_{};
};

/// The blob estimate of a state with axes (a_1, a_2) = (λ_1, λ_2) in px at time t: axes sorted so
/// that semi_major >= semi_minor, θ turned by π/2 when they swap, and wrapped with the given period.
/// Shared by the UKF trackers.
[[nodiscard]] BlobEstimate blob_estimate_from(const BlobState& x_px_axes, const BlobCovariance& P, TimeUs t,
                                              double orientation_period_rad, bool valid) noexcept;

}  // namespace evlink::estimator
