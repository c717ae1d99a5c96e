#include "evlink/estimator/euclidean_ukf.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "blob_ukf_common.hpp"

namespace evlink::estimator {

EuclideanUkf::EuclideanUkf(const Config& config)
    : config_(config), core_(config.sigma_points), measurer_(config.measurement) {
  config_.validate();
}

void EuclideanUkf::reset(const BlobEstimate& initial) {
  x_.setZero();
  x_(kStateX) = initial.x;
  x_(kStateY) = initial.y;
  x_(kStateVx) = initial.vx;
  x_(kStateVy) = initial.vy;
  x_(kStateAxis1) = initial.semi_major;
  x_(kStateAxis2) = initial.semi_minor;
  x_(kStateTheta) = initial.theta;
  const double pos_std = std::max(config_.initial_position_std_px,
                                  std::isfinite(initial.position_std) ? initial.position_std : 0.0);
  BlobTangent sd;
  // The GA-UKF's relative (log-space) axis uncertainty, linearised at the initial axes.
  sd << pos_std, pos_std, config_.initial_velocity_std_px_per_s, config_.initial_velocity_std_px_per_s,
      config_.initial_log_axis_std * std::abs(initial.semi_major),
      config_.initial_log_axis_std * std::abs(initial.semi_minor), config_.initial_orientation_std_rad,
      config_.initial_angular_rate_std_rad_per_s;
  P_ = sd.array().square().matrix().asDiagonal();
  t_ = initial.t;
  initialised_ = true;
  failed_ = !x_.allFinite() || !(P_.diagonal().minCoeff() > 0.0);
  unsupported_ = 0;
  minor_history_.clear();
  support_.clear();
  nonpositive_sigma_ = 0;
  stats_ = TrackerStats{};
}

double EuclideanUkf::minor_axis_trend() const noexcept {
  if (!minor_history_.ready()) return 0.0;
  const double d = config_.minor_axis_trend_gain * minor_history_.delta();
  const double limit = config_.minor_axis_trend_limit * std::abs(minor_history_.last());
  return std::clamp(d, -limit, limit);
}

void EuclideanUkf::accept(EventSpan packet, TimeUs t_end) {
  if (!initialised_) throw std::logic_error("EuclideanUkf::accept() called before reset()");
  detail::check_packet_end("EuclideanUkf", t_end, t_);
  const double dt = static_cast<double>(t_end - t_) * 1e-6;
  BlobState x = x_;
  BlobCovariance P = P_;
  bool ok = !failed_;
  std::uint64_t nonpositive = 0;

  const double trend = minor_axis_trend();
  if (ok && (dt > 0.0 || trend != 0.0)) {
    const auto f = [dt, trend, &nonpositive](const BlobState& s) -> BlobState {
      if (s(kStateAxis1) <= 0.0 || s(kStateAxis2) <= 0.0) ++nonpositive;
      BlobState o = detail::blob_advance(s, dt);  // θ not wrapped
      o(kStateAxis1) += trend;
      o(kStateAxis2) += trend;
      return o;
    };
    ok = core_.predict(space_, f, detail::blob_process_noise(config_, dt, x_(kStateAxis1), x_(kStateAxis2)), x, P);
  }

  const EventGate gate = detail::blob_event_gate(config_, x, P, x(kStateAxis1) * x(kStateAxis1),
                                                 x(kStateAxis2) * x(kStateAxis2));
  const BlobMeasurement m = measurer_.measure(packet, t_end, &gate);  // throws before any commit

  ++stats_.packets;
  stats_.events_used += m.events_used;
  stats_.events_rejected += m.events_rejected;
  bool updated = false;
  const bool weak = m.valid && support_.weak(static_cast<double>(m.events_used), config_.min_support_fraction);
  if (ok && m.valid && !weak) {
    const double tau = config_.centroid_time_correction ? m.mean_age_s : 0.0;
    const auto h = [tau, &nonpositive](const BlobState& s) -> BlobMeasurementVector {
      if (s(kStateAxis1) <= 0.0 || s(kStateAxis2) <= 0.0) ++nonpositive;
      BlobMeasurementVector z;
      z << s(kStateX) - s(kStateVx) * tau, s(kStateY) - s(kStateVy) * tau, s(kStateAxis1), s(kStateAxis2),
          s(kStateTheta);
      return z;
    };
    BlobMeasurementCovariance R = BlobMeasurementCovariance::Zero();
    R.topLeftCorner<2, 2>() = m.centre_covariance_px2;
    R(kMeasAxis1, kMeasAxis1) = m.log_axis_variance * m.semi_major_px * m.semi_major_px;
    R(kMeasAxis2, kMeasAxis2) = m.log_axis_variance * m.semi_minor_px * m.semi_minor_px;
    R(kMeasTheta, kMeasTheta) = m.orientation_variance;
    BlobUnscentedCore::MeasurementPrediction pred;
    if (!core_.predict_measurement(space_, mspace_, h, x, P, R, pred)) {
      ok = false;
    } else {
      BlobMeasurementVector z;
      z << m.centre_px.x(), m.centre_px.y(), m.semi_major_px, m.semi_minor_px, m.theta;
      const BlobMeasurementVector nu = z - pred.z_hat;  // θ not wrapped: the ablation
      const Eigen::Vector2d nu_centre = nu.head<2>();
      const Eigen::Matrix2d s_centre = pred.S.topLeftCorner<2, 2>();
      const Eigen::Vector2d s_inv_nu = s_centre.ldlt().solve(nu_centre);
      if (nu_centre.dot(s_inv_nu) <= config_.gate_chi2) {  // the GA-UKF's centre gate
        BlobUnscentedCore::correct(space_, pred, nu, x, P);
        updated = true;
      } else {
        ++stats_.gated;
      }
    }
  } else if (!m.valid || weak) {
    ++stats_.sparse;
  }
  nonpositive_sigma_ += nonpositive;

  if (ok) ok = x.allFinite() && P.allFinite() && P.diagonal().minCoeff() > 0.0;
  t_ = t_end;
  if (!ok) {
    if (!failed_) ++stats_.numerical_failures;
    failed_ = true;
    return;
  }
  x_ = x;
  P_ = P;
  if (updated) {
    ++stats_.updates;
    unsupported_ = 0;
    minor_history_.updated(std::min(x_(kStateAxis1), x_(kStateAxis2)));
    support_.updated(static_cast<double>(m.events_used));
  } else {
    ++unsupported_;
    minor_history_.clear();
  }
}

BlobEstimate EuclideanUkf::estimate() const noexcept {
  const bool positive = x_(kStateAxis1) > 0.0 && x_(kStateAxis2) > 0.0;
  // The naive filter reports its raw θ; only the estimate's representative is wrapped.
  return blob_estimate_from(x_, P_, t_, kTwoPi, initialised_ && !failed_ && positive);
}

BlobEstimate EuclideanUkf::predict(TimeUs t) const noexcept {
  const double dt = static_cast<double>(t - t_) * 1e-6;
  const BlobState xp = detail::blob_advance(x_, dt);
  const BlobCovariance Pp = detail::blob_advance_covariance(P_, dt) +
                            detail::blob_process_noise(config_, std::abs(dt), x_(kStateAxis1), x_(kStateAxis2));
  const bool positive = x_(kStateAxis1) > 0.0 && x_(kStateAxis2) > 0.0;
  return blob_estimate_from(xp, Pp, t, kTwoPi, initialised_ && !failed_ && positive);
}

bool EuclideanUkf::lost() const noexcept {
  return detail::blob_track_lost(config_, initialised_ && !failed_, unsupported_, P_,
                                 std::max(x_(kStateAxis1), x_(kStateAxis2)));
}

}  // namespace evlink::estimator
