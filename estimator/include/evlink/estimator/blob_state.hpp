// The blob state of the GA-UKF (paper eq. (8), gaukf_state_vector) and of its Euclidean ablation,
// and the per-packet measurement vector (eq. (12), meas_mod), as points of product manifolds:
//
//   state        x = [x, y, v_x, v_y, a_1, a_2, θ, ω]      ∈ R^6 × S^1 × R   (tangent dim 8)
//   measurement  z = [x_blob, y_blob, a_1, a_2, θ]         ∈ R^4 × S^1       (tangent dim 5)
//
// where (a_1, a_2) are the semi-axes in the coordinates the filter works in: a_i = log λ_i for the
// GA-UKF ("axis lengths in log space", Algorithm 1) and a_i = λ_i (px) for the Euclidean ablation.
// θ is the orientation of axis 1 (rad): on S^1 with period 2π as printed in the paper, or period π
// when the filter treats the ellipse orientation as axial (an ellipse is unchanged by θ → θ + π).
// Units: px, px/s, rad, rad/s.
#pragma once

#include <Eigen/Core>

#include "evlink/estimator/manifold.hpp"

namespace evlink::estimator {

/// Tangent (and ambient) dimension of the blob state.
inline constexpr int kBlobStateDim = 8;
/// Tangent (and ambient) dimension of the blob measurement.
inline constexpr int kBlobMeasurementDim = 5;

/// Indices into the blob state.
enum BlobStateIndex : int {
  kStateX = 0,
  kStateY = 1,
  kStateVx = 2,
  kStateVy = 3,
  kStateAxis1 = 4,
  kStateAxis2 = 5,
  kStateTheta = 6,
  kStateOmega = 7,
};

/// Indices into the blob measurement.
enum BlobMeasurementIndex : int {
  kMeasX = 0,
  kMeasY = 1,
  kMeasAxis1 = 2,
  kMeasAxis2 = 3,
  kMeasTheta = 4,
};

using BlobState = Eigen::Matrix<double, kBlobStateDim, 1>;
using BlobTangent = Eigen::Matrix<double, kBlobStateDim, 1>;
using BlobCovariance = Eigen::Matrix<double, kBlobStateDim, kBlobStateDim>;
using BlobMeasurementVector = Eigen::Matrix<double, kBlobMeasurementDim, 1>;
using BlobMeasurementCovariance = Eigen::Matrix<double, kBlobMeasurementDim, kBlobMeasurementDim>;

using BlobStateManifold = RnS1Manifold<kBlobStateDim>;
using BlobMeasurementManifold = RnS1Manifold<kBlobMeasurementDim>;

/// Period of the orientation (rad): π when it is treated as axial, 2π otherwise.
[[nodiscard]] constexpr double orientation_period(bool axial) noexcept { return axial ? kPi : kTwoPi; }

/// The GA-UKF state manifold: θ wrapped with the given orientation period.
[[nodiscard]] constexpr BlobStateManifold blob_state_manifold(bool axial) noexcept {
  return BlobStateManifold(kStateTheta, orientation_period(axial));
}

/// The GA-UKF measurement manifold: θ wrapped with the given orientation period.
[[nodiscard]] constexpr BlobMeasurementManifold blob_measurement_manifold(bool axial) noexcept {
  return BlobMeasurementManifold(kMeasTheta, orientation_period(axial));
}

}  // namespace evlink::estimator
