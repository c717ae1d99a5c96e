#include "evlink/estimator/ga_ukf.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "blob_ukf_common.hpp"

namespace evlink::estimator {

namespace {

bool finite_nonneg(double v) { return std::isfinite(v) && v >= 0.0; }
bool finite_pos(double v) { return std::isfinite(v) && v > 0.0; }

}  // namespace

namespace detail {

double max_eigenvalue_2x2(double a, double b, double d) noexcept {
  return std::max(0.5 * (a + d) + std::hypot(0.5 * (a - d), b), 0.0);
}

BlobCovariance blob_process_noise(const BlobUkfConfig& c, double dt, double axis_scale1, double axis_scale2) noexcept {
  const double dt2 = dt * dt;
  const double dt3 = dt2 * dt;
  BlobCovariance Q = BlobCovariance::Zero();
  const double qa = c.acceleration_noise_psd;
  for (int axis = 0; axis < 2; ++axis) {
    const int p = kStateX + axis;
    const int v = kStateVx + axis;
    Q(p, p) = qa * dt3 / 3.0;
    Q(p, v) = Q(v, p) = qa * dt2 / 2.0;
    Q(v, v) = qa * dt;
  }
  Q(kStateAxis1, kStateAxis1) = c.log_axis_noise_psd * dt * axis_scale1 * axis_scale1;
  Q(kStateAxis2, kStateAxis2) = c.log_axis_noise_psd * dt * axis_scale2 * axis_scale2;
  const double qw = c.angular_acceleration_noise_psd;
  Q(kStateTheta, kStateTheta) = c.orientation_noise_psd * dt + qw * dt3 / 3.0;
  Q(kStateTheta, kStateOmega) = Q(kStateOmega, kStateTheta) = qw * dt2 / 2.0;
  Q(kStateOmega, kStateOmega) = qw * dt;
  return Q;
}

BlobState blob_advance(const BlobState& x, double dt) noexcept {
  BlobState o = x;
  o(kStateX) += x(kStateVx) * dt;
  o(kStateY) += x(kStateVy) * dt;
  o(kStateTheta) += x(kStateOmega) * dt;
  return o;
}

BlobCovariance blob_advance_covariance(const BlobCovariance& P, double dt) noexcept {
  BlobCovariance F = BlobCovariance::Identity();
  F(kStateX, kStateVx) = F(kStateY, kStateVy) = F(kStateTheta, kStateOmega) = dt;
  return F * P * F.transpose();
}

EventGate blob_event_gate(const BlobUkfConfig& c, const BlobState& x, const BlobCovariance& P, double l1,
                          double l2) noexcept {
  EventGate out;
  out.centre_px = Eigen::Vector2d(x(kStateX), x(kStateY));
  out.velocity_px_per_s = Eigen::Vector2d(x(kStateVx), x(kStateVy));
  const double cs = std::cos(x(kStateTheta));
  const double sn = std::sin(x(kStateTheta));
  Eigen::Matrix2d g;
  g(0, 0) = l1 * cs * cs + l2 * sn * sn;
  g(1, 1) = l1 * sn * sn + l2 * cs * cs;
  g(0, 1) = g(1, 0) = (l1 - l2) * cs * sn;
  g += P.topLeftCorner<2, 2>();
  g.diagonal().array() += c.event_gate_floor_px * c.event_gate_floor_px;
  out.information = g.ldlt().solve(Eigen::Matrix2d::Identity());
  out.chi2 = c.event_gate_chi2;
  if (!out.information.allFinite()) out.information.setZero();  // degenerate: accept all
  return out;
}

void check_packet_end(const char* tracker, TimeUs t_end, TimeUs track_t) {
  if (t_end < track_t) {
    throw std::out_of_range(std::string(tracker) + "::accept(): packet end " + std::to_string(t_end) +
                            " us precedes the track time " + std::to_string(track_t) + " us");
  }
}

bool blob_track_lost(const BlobUkfConfig& c, bool usable, int unsupported_packets, const BlobCovariance& P,
                     double semi_major_px) noexcept {
  if (!usable) return true;
  if (unsupported_packets >= c.max_unsupported_packets) return true;
  if (!(semi_major_px <= c.max_semi_axis_px)) return true;
  const double var = max_eigenvalue_2x2(P(kStateX, kStateX), P(kStateX, kStateY), P(kStateY, kStateY));
  return var > c.max_position_std_px * c.max_position_std_px;
}

}  // namespace detail

void BlobUkfConfig::validate() const {
  require(finite_nonneg(acceleration_noise_psd), "acceleration_noise_psd", "must be finite and >= 0 (px^2/s^3)");
  require(finite_nonneg(log_axis_noise_psd), "log_axis_noise_psd", "must be finite and >= 0 (1/s)");
  require(finite_nonneg(orientation_noise_psd), "orientation_noise_psd", "must be finite and >= 0 (rad^2/s)");
  require(finite_nonneg(angular_acceleration_noise_psd), "angular_acceleration_noise_psd",
          "must be finite and >= 0 (rad^2/s^3)");
  require(finite_nonneg(minor_axis_trend_gain), "minor_axis_trend_gain", "must be finite and >= 0 (dimensionless)");
  require(finite_nonneg(minor_axis_trend_limit), "minor_axis_trend_limit", "must be finite and >= 0 (log units)");
  require(gate_chi2 > 0.0 && !std::isnan(gate_chi2), "gate_chi2", "must be > 0 (dimensionless; +inf disables)");
  require(event_gate_chi2 > 0.0 && !std::isnan(event_gate_chi2), "event_gate_chi2",
          "must be > 0 (dimensionless; +inf disables)");
  require(finite_nonneg(event_gate_floor_px), "event_gate_floor_px", "must be finite and >= 0 (px)");
  require(finite_pos(initial_position_std_px), "initial_position_std_px", "must be finite and > 0 (px)");
  require(finite_pos(initial_velocity_std_px_per_s), "initial_velocity_std_px_per_s",
          "must be finite and > 0 (px/s)");
  require(finite_pos(initial_log_axis_std), "initial_log_axis_std", "must be finite and > 0 (log units)");
  require(finite_pos(initial_orientation_std_rad), "initial_orientation_std_rad", "must be finite and > 0 (rad)");
  require(finite_pos(initial_angular_rate_std_rad_per_s), "initial_angular_rate_std_rad_per_s",
          "must be finite and > 0 (rad/s)");
  require(min_support_fraction >= 0.0 && min_support_fraction < 1.0, "min_support_fraction",
          "must be in [0, 1) (fraction of the running mean of gated events)");
  require(max_unsupported_packets >= 1, "max_unsupported_packets", "must be >= 1 (packets)");
  require(finite_pos(max_position_std_px), "max_position_std_px", "must be finite and > 0 (px)");
  require(finite_pos(max_semi_axis_px), "max_semi_axis_px", "must be finite and > 0 (px)");
}

BlobEstimate blob_estimate_from(const BlobState& x, const BlobCovariance& P, TimeUs t,
                                double orientation_period_rad, bool valid) noexcept {
  constexpr double kTinyAxis = 1e-9;
  BlobEstimate e;
  e.t = t;
  e.x = x(kStateX);
  e.y = x(kStateY);
  e.vx = x(kStateVx);
  e.vy = x(kStateVy);
  double major = x(kStateAxis1);
  double minor = x(kStateAxis2);
  double theta = x(kStateTheta);
  if (minor > major) {
    std::swap(major, minor);
    theta += 0.5 * kPi;  // axis 2 is perpendicular to axis 1
  }
  e.semi_minor = std::max(minor, kTinyAxis);
  e.semi_major = std::max(major, e.semi_minor);
  e.theta = wrap_period(theta, orientation_period_rad);
  e.position_std = std::sqrt(detail::max_eigenvalue_2x2(P(kStateX, kStateX), P(kStateX, kStateY), P(kStateY, kStateY)));
  e.valid = valid && x.allFinite() && P.allFinite();
  return e;
}

GaUkf::GaUkf(const Config& config)
    : config_(config),
      core_(config.sigma_points),
      measurer_(config.measurement),
      space_(blob_state_manifold(config.axial_orientation)),
      mspace_(blob_measurement_manifold(config.axial_orientation)) {
  config_.validate();
}

void GaUkf::reset(const BlobEstimate& initial) {
  x_.setZero();
  x_(kStateX) = initial.x;
  x_(kStateY) = initial.y;
  x_(kStateVx) = initial.vx;
  x_(kStateVy) = initial.vy;
  x_(kStateAxis1) = std::log(std::max(initial.semi_major, 0.1));
  x_(kStateAxis2) = std::log(std::max(initial.semi_minor, 0.1));
  x_(kStateTheta) = initial.theta;
  x_ = space_.normalised(x_);
  const double pos_std = std::max(config_.initial_position_std_px,
                                  std::isfinite(initial.position_std) ? initial.position_std : 0.0);
  BlobTangent sd;
  sd << pos_std, pos_std, config_.initial_velocity_std_px_per_s, config_.initial_velocity_std_px_per_s,
      config_.initial_log_axis_std, config_.initial_log_axis_std, config_.initial_orientation_std_rad,
      config_.initial_angular_rate_std_rad_per_s;
  P_ = sd.array().square().matrix().asDiagonal();
  cap_orientation_variance(P_);
  t_ = initial.t;
  initialised_ = true;
  failed_ = !x_.allFinite();
  unsupported_ = 0;
  minor_history_.clear();
  support_.clear();
  last_chi2_ = 0.0;
  last_measurement_ = BlobMeasurement{};
  stats_ = TrackerStats{};
}

double GaUkf::minor_axis_trend() const noexcept {
  const double d = config_.minor_axis_trend_gain * minor_history_.delta();
  return std::clamp(d, -config_.minor_axis_trend_limit, config_.minor_axis_trend_limit);
}

void GaUkf::cap_orientation_variance(BlobCovariance& P) const noexcept {
  // Sigma points at ±γσ_θ must stay within half a period of the mean, or the wrap folds them back.
  const double cap = 0.45 * space_.period() / core_.gamma();
  const double var = P(kStateTheta, kStateTheta);
  if (var > cap * cap) {
    const double s = cap / std::sqrt(var);
    P.row(kStateTheta) *= s;
    P.col(kStateTheta) *= s;
  }
}

void GaUkf::accept(EventSpan packet, TimeUs t_end) {
  if (!initialised_) throw std::logic_error("GaUkf::accept() called before reset()");
  detail::check_packet_end("GaUkf", t_end, t_);
  const double dt = static_cast<double>(t_end - t_) * 1e-6;
  BlobState x = x_;
  BlobCovariance P = P_;
  bool ok = !failed_;

  // Predict (eq. 10).
  const double trend = minor_axis_trend();
  if (ok && (dt > 0.0 || trend != 0.0)) {
    const BlobStateManifold& space = space_;
    const auto f = [dt, trend, &space](const BlobState& s) -> BlobState {
      BlobState o = detail::blob_advance(s, dt);
      o(kStateAxis1) += trend;
      o(kStateAxis2) += trend;
      return space.normalised(o);
    };
    ok = core_.predict(space_, f, detail::blob_process_noise(config_, dt, 1.0, 1.0), x, P);
    if (ok) cap_orientation_variance(P);
  }

  // Measure (eqs. 11-12), using only events near the predicted blob.
  const EventGate gate =
      detail::blob_event_gate(config_, x, P, std::exp(2.0 * x(kStateAxis1)), std::exp(2.0 * x(kStateAxis2)));
  const BlobMeasurement m = measurer_.measure(packet, t_end, &gate);  // throws before any commit

  ++stats_.packets;
  stats_.events_used += m.events_used;
  stats_.events_rejected += m.events_rejected;
  last_measurement_ = m;
  last_chi2_ = 0.0;
  bool updated = false;
  const bool weak = m.valid && support_.weak(static_cast<double>(m.events_used), config_.min_support_fraction);
  if (ok && m.valid && !weak) {
    const double tau = config_.centroid_time_correction ? m.mean_age_s : 0.0;
    const auto h = [tau](const BlobState& s) -> BlobMeasurementVector {
      BlobMeasurementVector z;
      z << s(kStateX) - s(kStateVx) * tau, s(kStateY) - s(kStateVy) * tau, s(kStateAxis1), s(kStateAxis2),
          s(kStateTheta);
      return z;
    };
    BlobMeasurementCovariance R = BlobMeasurementCovariance::Zero();
    R.topLeftCorner<2, 2>() = m.centre_covariance_px2;
    R(kMeasAxis1, kMeasAxis1) = R(kMeasAxis2, kMeasAxis2) = m.log_axis_variance;
    R(kMeasTheta, kMeasTheta) = m.orientation_variance;
    BlobUnscentedCore::MeasurementPrediction pred;
    if (!core_.predict_measurement(space_, mspace_, h, x, P, R, pred)) {
      ok = false;
    } else {
      BlobMeasurementVector z;
      z << m.centre_px.x(), m.centre_px.y(), std::log(m.semi_major_px), std::log(m.semi_minor_px), m.theta;
      BlobMeasurementVector nu = mspace_.minus(mspace_.normalised(z), pred.z_hat);
      double d2 = BlobUnscentedCore::mahalanobis_squared(pred, nu);
      if (config_.axial_orientation) {
        // The same ellipse with its axes labelled the other way round.
        BlobMeasurementVector z_swapped;
        z_swapped << z(kMeasX), z(kMeasY), z(kMeasAxis2), z(kMeasAxis1), z(kMeasTheta) + 0.5 * kPi;
        const BlobMeasurementVector nu_swapped = mspace_.minus(mspace_.normalised(z_swapped), pred.z_hat);
        const double d2_swapped = BlobUnscentedCore::mahalanobis_squared(pred, nu_swapped);
        if (d2_swapped < d2) {
          nu = nu_swapped;
          d2 = d2_swapped;
        }
      }
      // Association is decided on the centre alone: a shape or orientation outlier (a few noise
      // events inside the gate move the second moments a lot) must not throw away the position.
      const Eigen::Vector2d nu_centre = nu.head<2>();
      const Eigen::Matrix2d s_centre = pred.S.topLeftCorner<2, 2>();
      const Eigen::Vector2d s_inv_nu = s_centre.ldlt().solve(nu_centre);
      last_chi2_ = nu_centre.dot(s_inv_nu);
      if (last_chi2_ <= config_.gate_chi2) {
        BlobUnscentedCore::correct(space_, pred, nu, x, P);  // eq. (13): log λ ← log λ + K_λ ν
        cap_orientation_variance(P);
        updated = true;
      } else {
        ++stats_.gated;
      }
    }
  } else if (!m.valid || weak) {
    ++stats_.sparse;
  }

  if (ok) ok = x.allFinite() && P.allFinite() && P.diagonal().minCoeff() > 0.0;
  t_ = t_end;
  if (!ok) {
    // Keep the last good state for estimate(); the track is reported lost.
    if (!failed_) ++stats_.numerical_failures;
    failed_ = true;
    return;
  }
  x_ = space_.normalised(x);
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

BlobEstimate GaUkf::estimate() const noexcept {
  BlobState xp = x_;
  xp(kStateAxis1) = std::exp(x_(kStateAxis1));
  xp(kStateAxis2) = std::exp(x_(kStateAxis2));
  return blob_estimate_from(xp, P_, t_, space_.period(), initialised_ && !failed_);
}

BlobEstimate GaUkf::predict(TimeUs t) const noexcept {
  const double dt = static_cast<double>(t - t_) * 1e-6;
  BlobState xp = detail::blob_advance(x_, dt);
  xp(kStateAxis1) = std::exp(x_(kStateAxis1));
  xp(kStateAxis2) = std::exp(x_(kStateAxis2));
  const BlobCovariance Pp =
      detail::blob_advance_covariance(P_, dt) + detail::blob_process_noise(config_, std::abs(dt), 1.0, 1.0);
  return blob_estimate_from(xp, Pp, t, space_.period(), initialised_ && !failed_);
}

bool GaUkf::lost() const noexcept {
  return detail::blob_track_lost(config_, initialised_ && !failed_, unsupported_, P_,
                                 std::exp(std::max(x_(kStateAxis1), x_(kStateAxis2))));
}

}  // namespace evlink::estimator
