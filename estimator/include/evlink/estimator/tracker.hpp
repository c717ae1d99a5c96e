// The interface every single-transmitter blob tracker implements (GA-UKF, the Euclidean UKF
// ablation and the per-event EKF baseline), so that the pipeline, the tests and the benchmark can
// swap them without knowing which one runs.
#pragma once

#include <cstdint>
#include <string_view>

#include "evlink/core/event.hpp"

namespace evlink::estimator {

/// What every tracker reports after each packet. Pixel coordinates are those of evlink::Event
/// (x to the right, y down); the semi-axes are the 1-sigma extents of the blob's event
/// distribution (the square roots of the eigenvalues of its spatial covariance), not the edge of
/// the lit disc (a uniformly lit disc of radius r has semi-axes r/2).
struct BlobEstimate {
  TimeUs t = 0;                           ///< time of the estimate (end of the last packet), µs
  double x = 0, y = 0;                    ///< centre (px)
  double vx = 0, vy = 0;                  ///< velocity (px/s)
  double semi_major = 1, semi_minor = 1;  ///< semi-axes (px), semi_major >= semi_minor > 0
  double theta = 0;                       ///< orientation of the major axis (rad)
  double position_std = 0;                ///< sqrt of the largest eigenvalue of the position covariance (px)
  bool valid = false;                     ///< false before reset() and after a numerical failure
};

/// Counters a tracker keeps about the packets it was given (diagnostics; never reset by accept()).
struct TrackerStats {
  std::uint64_t packets = 0;          ///< accept() calls since reset()
  std::uint64_t updates = 0;          ///< packets whose measurement updated the state
  std::uint64_t gated = 0;            ///< packets whose measurement failed the Mahalanobis gate
  std::uint64_t sparse = 0;           ///< packets with too little support to measure
  std::uint64_t events_used = 0;      ///< events that passed the per-event gate
  std::uint64_t events_rejected = 0;  ///< events outside the per-event gate
  std::uint64_t numerical_failures = 0;  ///< steps abandoned because a covariance lost definiteness
};

/// One transmitter's tracker. Not thread-safe; one instance per track.
class Tracker {
 public:
  virtual ~Tracker() = default;

  /// Short stable name for logs and reports: "gaukf", "ekf" or "ukf".
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;

  /// Starts a track from an acquisition result (its t, centre, velocity, axes, orientation).
  virtual void reset(const BlobEstimate& initial) = 0;

  /// Processes one packet of events near the track (already spatially filtered), time-sorted,
  /// none later than t_end; t_end (µs) is the end of the packet and must not precede the time of
  /// the previous packet. Throws std::logic_error before reset() and std::out_of_range when the
  /// packet is not time-sorted or runs past t_end (the state is left unchanged then).
  virtual void accept(EventSpan packet, TimeUs t_end) = 0;

  /// The estimate after the last accept() (or the reset() state).
  [[nodiscard]] virtual BlobEstimate estimate() const noexcept = 0;

  /// The blob predicted at time t (µs) from the current state (constant velocity), with the
  /// position uncertainty grown accordingly; for placing the next region of interest.
  [[nodiscard]] virtual BlobEstimate predict(TimeUs t) const noexcept = 0;

  /// True when the track has had no support for too long or its position uncertainty grew past
  /// the configured limit (or the filter failed numerically); the pipeline should re-acquire.
  [[nodiscard]] virtual bool lost() const noexcept = 0;
};

}  // namespace evlink::estimator
