// What the GA-UKF and its Euclidean ablation share (internal to evlink::estimator; defined in
// ga_ukf.cpp). The two filters differ in how they represent the axes (log λ on R² × S¹ against
// plain px in R⁸) and in the wrap of θ — which is the point of the ablation — and in nothing
// else, so the constant-velocity model, the association gate, and the loss test are written once
// here (the minor-axis history is ga_ukf.hpp's MinorAxisHistory):
//
//   Q(dt)   white-noise-acceleration blocks for (x, vx), (y, vy) and (θ, ω) (paper eq. 10), plus
//           the axis random walk q_λ·dt·s_i², s_i = 1 in log space (GA-UKF), s_i = λ_i in px (the
//           Euclidean filter's linearisation of the same relative noise);
//   gate    G = (R(θ) diag(l1, l2) R(θ)ᵀ + P_xy + floor²·I)⁻¹ around the predicted centre, which the
//           moment estimator moves back to each event's time with the predicted velocity;
//   lost    no update for max_unsupported_packets packets, the largest position std above
//           max_position_std_px, or the blob's semi-major axis above max_semi_axis_px.
#pragma once

#include "evlink/core/event.hpp"
#include "evlink/estimator/blob_measurement.hpp"
#include "evlink/estimator/blob_state.hpp"
#include "evlink/estimator/ga_ukf.hpp"

namespace evlink::estimator::detail {

/// Largest eigenvalue of the symmetric 2×2 block [[a, b], [b, d]], clamped at 0.
[[nodiscard]] double max_eigenvalue_2x2(double a, double b, double d) noexcept;

/// Process noise Q(dt) (see the file comment); axis_scale1/2 multiply the axis noise's std.
[[nodiscard]] BlobCovariance blob_process_noise(const BlobUkfConfig& c, double dt_s, double axis_scale1,
                                                double axis_scale2) noexcept;

/// Constant-velocity prediction of the mean (axes untouched) and of the covariance by F·P·Fᵀ.
[[nodiscard]] BlobState blob_advance(const BlobState& x, double dt_s) noexcept;
[[nodiscard]] BlobCovariance blob_advance_covariance(const BlobCovariance& P, double dt_s) noexcept;

/// The association gate around the predicted state x (with covariance P) whose ellipse has the
/// axis variances l1_px2, l2_px2 (px²) along θ = x(kStateTheta) and its normal.
[[nodiscard]] EventGate blob_event_gate(const BlobUkfConfig& c, const BlobState& x, const BlobCovariance& P,
                                        double l1_px2, double l2_px2) noexcept;

/// Throws std::out_of_range naming `tracker` when a packet ends before the track time.
void check_packet_end(const char* tracker, TimeUs t_end, TimeUs track_t);

/// lost() of both filters.
[[nodiscard]] bool blob_track_lost(const BlobUkfConfig& c, bool usable, int unsupported_packets,
                                   const BlobCovariance& P, double semi_major_px) noexcept;

}  // namespace evlink::estimator::detail
