// The naive ablation of the GA-UKF: the same tracker, the same process and measurement models
// (ga_ukf.hpp, eqs. (9)–(12) of the seed paper) and the same scaled UKF, but with the geometry
// removed, as the paper's "Geometry-Aware State Estimation" section describes the naive filter:
//
//   state        x = [x, y, v_x, v_y, λ_1, λ_2, θ, ω] ∈ R^8   (axes in px, not log; θ a real number)
//   measurement  z = [x_blob, y_blob, λ_major, λ_minor, θ_major] ∈ R^5
//   plus/minus   plain vector addition/subtraction; sigma-point means arithmetic; θ never wrapped
//   process      λ_i ← λ_i + δλ_minor with δλ_minor = λ_minor,k−1 − λ_minor,k−2 (clamped to the
//                same relative limit), θ ← θ + ω Δt
//   noise        the GA-UKF's log-space noise mapped to px: σ_λ = λ σ_log λ
//
// It exists to show why the geometry matters; two failure modes are demonstrated in
// tests/estimator/estimator/euclidean_ukf_test.cpp:
//   - sigma points with λ <= 0 for a small blob with an uncertain size (counted in
//     nonpositive_axis_sigma_points(); the GA-UKF's exp(log λ) cannot produce them);
//   - orientation: the measured major-axis angle lives in [−π/2, π/2) and jumps by π when the
//     blob's orientation crosses ±π/2; unwrapped, the innovation is ≈ π and the filter takes the
//     long way round (or, gated, loses the track).
// Config::axial_orientation is ignored (the naive filter has no notion of a wrap).
#pragma once

#include <cstdint>
#include <string_view>

#include "evlink/estimator/blob_measurement.hpp"
#include "evlink/estimator/blob_state.hpp"
#include "evlink/estimator/ga_ukf.hpp"
#include "evlink/estimator/tracker.hpp"

namespace evlink::estimator {

/// The Euclidean (geometry-unaware) UKF blob tracker; see the file comment.
class EuclideanUkf final : public Tracker {
 public:
  using Config = BlobUkfConfig;

  /// Throws ConfigError naming the field when the configuration is invalid.
  explicit EuclideanUkf(const Config& config = {});

  [[nodiscard]] std::string_view name() const noexcept override { return "ukf"; }
  void reset(const BlobEstimate& initial) override;
  void accept(EventSpan packet, TimeUs t_end) override;
  /// valid is false while an estimated axis is <= 0 (the reported axes are then clamped).
  [[nodiscard]] BlobEstimate estimate() const noexcept override;
  [[nodiscard]] BlobEstimate predict(TimeUs t) const noexcept override;
  [[nodiscard]] bool lost() const noexcept override;

  [[nodiscard]] const Config& config() const noexcept { return config_; }
  [[nodiscard]] const TrackerStats& stats() const noexcept { return stats_; }
  /// State (axes in px, θ unwrapped) and covariance at time().
  [[nodiscard]] const BlobState& state() const noexcept { return x_; }
  [[nodiscard]] const BlobCovariance& covariance() const noexcept { return P_; }
  [[nodiscard]] TimeUs time() const noexcept { return t_; }
  /// Sigma points (over all predicts and updates since reset) that had an axis <= 0.
  [[nodiscard]] std::uint64_t nonpositive_axis_sigma_points() const noexcept { return nonpositive_sigma_; }

 private:
  [[nodiscard]] double minor_axis_trend() const noexcept;

  Config config_;
  BlobUnscentedCore core_;
  BlobMomentEstimator measurer_;
  RnS1Manifold<kBlobStateDim> space_;        // plain R^8
  RnS1Manifold<kBlobMeasurementDim> mspace_;  // plain R^5
  BlobState x_ = BlobState::Zero();
  BlobCovariance P_ = BlobCovariance::Identity();
  TimeUs t_ = 0;
  bool initialised_ = false;
  bool failed_ = false;
  int unsupported_ = 0;
  MinorAxisHistory minor_history_;  // minor axis (px) of the two previous updated posteriors
  SupportLevel support_;            // gated events of the updated packets
  std::uint64_t nonpositive_sigma_ = 0;
  TrackerStats stats_{};
};

}  // namespace evlink::estimator
