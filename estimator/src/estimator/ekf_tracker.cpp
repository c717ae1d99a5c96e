#include "evlink/estimator/ekf_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

#include "evlink/core/error.hpp"
#include "evlink/estimator/manifold.hpp"

#include "blob_ukf_common.hpp"  // max_eigenvalue_2x2

namespace evlink::estimator {

namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Jacobian3 = Eigen::Matrix<double, 3, EkfTracker::kDim>;
using Gain3t = Eigen::Matrix<double, 3, EkfTracker::kDim>;

using detail::max_eigenvalue_2x2;

}  // namespace

EkfTracker::EkfTracker(const Config& config) : config_(config) {
  for (int i = 0; i < kDim; ++i) {
    require(std::isfinite(config.initial_variance[static_cast<std::size_t>(i)]) &&
                config.initial_variance[static_cast<std::size_t>(i)] > 0.0,
            "initial_variance", "every entry must be finite and > 0 (state units squared)");
    require(std::isfinite(config.process_noise[static_cast<std::size_t>(i)]) &&
                config.process_noise[static_cast<std::size_t>(i)] >= 0.0,
            "process_noise", "every entry must be finite and >= 0 (state units squared per s)");
  }
  require(config.ring_length >= 2 && config.ring_length <= kMaxRingLength, "ring_length",
          "must be in [2, " + std::to_string(kMaxRingLength) + "] (events)");
  require(std::isfinite(config.base_gate_px) && config.base_gate_px > 0.0, "base_gate_px",
          "must be finite and > 0 (px)");
  require(std::isfinite(config.gate_adapt_rate_per_s) && config.gate_adapt_rate_per_s >= 0.0,
          "gate_adapt_rate_per_s", "must be finite and >= 0 (1/s)");
  require(std::isfinite(config.gate_axis_factor) && config.gate_axis_factor > 0.0, "gate_axis_factor",
          "must be finite and > 0 (dimensionless)");
  require(std::isfinite(config.gate_adapt_position_variance_px2) && config.gate_adapt_position_variance_px2 > 0.0,
          "gate_adapt_position_variance_px2", "must be finite and > 0 (px^2)");
  require(std::isfinite(config.min_axis_px) && config.min_axis_px > 0.0, "min_axis_px",
          "must be finite and > 0 (px)");
  require(config.max_unsupported_packets >= 1, "max_unsupported_packets", "must be >= 1 (packets)");
  require(std::isfinite(config.max_position_std_px) && config.max_position_std_px > 0.0, "max_position_std_px",
          "must be finite and > 0 (px)");
  for (int i = 0; i < kDim; ++i) q_diag_(i) = config.process_noise[static_cast<std::size_t>(i)];
  // Without OFF events the ON/OFF offset d is unobservable (only p + d is seen): it is held at 0
  // with zero variance, so that p itself is the centre of the ON events.
  if (config.on_events_only) q_diag_(kDx) = q_diag_(kDy) = 0.0;
  gate_px_ = config.base_gate_px;
}

void EkfTracker::reset(const BlobEstimate& initial) {
  x_.setZero();
  x_(kPx) = initial.x;
  x_(kPy) = initial.y;
  x_(kVx) = initial.vx;
  x_(kVy) = initial.vy;
  x_(kLambda1) = std::max(initial.semi_major, config_.min_axis_px);
  x_(kLambda2) = std::max(initial.semi_minor, config_.min_axis_px);
  x_(kTheta) = initial.theta;
  P_.setZero();
  for (int i = 0; i < kDim; ++i) P_(i, i) = config_.initial_variance[static_cast<std::size_t>(i)];
  if (config_.on_events_only) P_(kDx, kDx) = P_(kDy, kDy) = 0.0;  // d ≡ 0 (see the constructor)
  t_event_ = t_end_ = t_gate_ = initial.t;
  gate_px_ = config_.base_gate_px;
  ring_head_ = 0;
  ring_count_ = 0;
  initialised_ = true;
  failed_ = !x_.allFinite();
  unsupported_ = 0;
  stats_ = TrackerStats{};
}

Eigen::Vector2d EkfTracker::whitened_residual(const State& x, const Eigen::Vector2d& e, int sigma,
                                              ResidualJacobian* J, Eigen::Vector2d* u) noexcept {
  const double c = std::cos(x(kTheta));
  const double s = std::sin(x(kTheta));
  const double a1 = 1.0 / x(kLambda1);
  const double a2 = 1.0 / x(kLambda2);
  const double sg = sigma >= 0 ? 1.0 : -1.0;
  const Eigen::Vector2d et(e.x() - x(kPx) - sg * x(kDx), e.y() - x(kPy) - sg * x(kDy));
  // u = R^T ẽ, y = R A u.
  const double u1 = c * et.x() + s * et.y();
  const double u2 = -s * et.x() + c * et.y();
  const double w1 = a1 * u1;
  const double w2 = a2 * u2;
  const Eigen::Vector2d y(c * w1 - s * w2, s * w1 + c * w2);
  if (u != nullptr) *u = Eigen::Vector2d(u1, u2);
  if (J != nullptr) {
    // M = R A R^T (symmetric).
    const double m00 = a1 * c * c + a2 * s * s;
    const double m11 = a1 * s * s + a2 * c * c;
    const double m01 = (a1 - a2) * c * s;
    J->setZero();
    (*J)(0, kPx) = -m00;
    (*J)(0, kPy) = -m01;
    (*J)(1, kPx) = -m01;
    (*J)(1, kPy) = -m11;
    (*J)(0, kDx) = -sg * m00;
    (*J)(0, kDy) = -sg * m01;
    (*J)(1, kDx) = -sg * m01;
    (*J)(1, kDy) = -sg * m11;
    // ∂y/∂λ_i = −R e_i u_i / λ_i²; column i of R is (c, s) resp. (−s, c).
    const double k1 = -u1 * a1 * a1;
    const double k2 = -u2 * a2 * a2;
    (*J)(0, kLambda1) = c * k1;
    (*J)(1, kLambda1) = s * k1;
    (*J)(0, kLambda2) = -s * k2;
    (*J)(1, kLambda2) = c * k2;
    // ∂y/∂θ = (a1 − a2) R [u2, u1]^T.
    const double da = a1 - a2;
    (*J)(0, kTheta) = da * (c * u2 - s * u1);
    (*J)(1, kTheta) = da * (s * u2 + c * u1);
  }
  return y;
}

double EkfTracker::shape_statistic(const State& x, std::span<const Eigen::Vector2d> u, ShapeJacobian* J) noexcept {
  double s1 = 0.0;
  double s2 = 0.0;
  for (const Eigen::Vector2d& uj : u) {
    s1 += uj.x() * uj.x();
    s2 += uj.y() * uj.y();
  }
  const double a1 = 1.0 / x(kLambda1);
  const double a2 = 1.0 / x(kLambda2);
  if (J != nullptr) {
    J->setZero();
    (*J)(0, kLambda1) = -2.0 * s1 * a1 * a1 * a1;
    (*J)(0, kLambda2) = -2.0 * s2 * a2 * a2 * a2;
  }
  return a1 * a1 * s1 + a2 * a2 * s2;
}

EkfTracker::State EkfTracker::propagate(const State& x, double dt) noexcept {
  State out = x;
  out(kPx) += dt * x(kVx);
  out(kPy) += dt * x(kVy);
  out(kTheta) += dt * x(kRate);
  return out;
}

void EkfTracker::process_event(const Event& ev) {
  const double dt = static_cast<double>(ev.t - t_event_) * 1e-6;
  t_event_ = ev.t;
  if (dt > 0.0) {
    x_ = propagate(x_, dt);
    // P ← F P F^T with F = I + dt (E_02 + E_13 + E_67): rows, then columns.
    P_.row(kPx) += dt * P_.row(kVx);
    P_.row(kPy) += dt * P_.row(kVy);
    P_.row(kTheta) += dt * P_.row(kRate);
    P_.col(kPx) += dt * P_.col(kVx);
    P_.col(kPy) += dt * P_.col(kVy);
    P_.col(kTheta) += dt * P_.col(kRate);
    P_.diagonal() += dt * q_diag_;
  }

  const int sigma = signed_polarity(ev);
  const Eigen::Vector2d e(static_cast<double>(ev.x), static_cast<double>(ev.y));
  // u = R(θ)^T ẽ against the prior p, θ and d joins the ring after the update.
  ResidualJacobian Jy;
  Eigen::Vector2d u_new;
  const Eigen::Vector2d y = whitened_residual(x_, e, sigma, &Jy, &u_new);
  ShapeJacobian Js;
  const double s = shape_statistic(x_, std::span<const Eigen::Vector2d>(ring_.data(), ring_count_), &Js);
  // Degrees of freedom counted with the current event: 2(n + 1) for n buffered events.
  const double n = static_cast<double>(ring_count_ + 1);

  Jacobian3 C;
  C.topRows<2>() = Jy;
  C.row(2) = Js;
  // An empty ring gives s = 0 and a zero Jacobian row, so the shape row carries no information.
  const Vec3 innovation(-y.x(), -y.y(), ring_count_ > 0 ? 2.0 * n - s : 0.0);
  Mat3 Rm = Mat3::Identity();
  Rm(2, 2) = 4.0 * n;

  const Eigen::Matrix<double, kDim, 3> PCt = P_ * C.transpose();
  Mat3 S = C * PCt + Rm;
  S = 0.5 * (S + S.transpose());
  const Eigen::LDLT<Mat3> ldlt(S);
  const Gain3t Kt = ldlt.solve(PCt.transpose());
  x_.noalias() += Kt.transpose() * innovation;
  P_.noalias() -= Kt.transpose() * PCt.transpose();
  P_ = 0.5 * (P_ + P_.transpose());
  x_(kLambda1) = std::max(x_(kLambda1), config_.min_axis_px);
  x_(kLambda2) = std::max(x_(kLambda2), config_.min_axis_px);
  x_(kTheta) = wrap_angle(x_(kTheta));

  // The ring holds the N − 1 events before the current one (see the file comment).
  const std::size_t capacity = config_.ring_length - 1;
  ring_[ring_head_] = u_new;
  ring_head_ = (ring_head_ + 1) % capacity;
  ring_count_ = std::min(ring_count_ + 1, capacity);
}

void EkfTracker::accept(EventSpan packet, TimeUs t_end) {
  if (!initialised_) throw std::logic_error("EkfTracker::accept() called before reset()");
  if (t_end < t_end_) {
    throw std::out_of_range("EkfTracker::accept(): packet end " + std::to_string(t_end) +
                            " us precedes the track time " + std::to_string(t_end_) + " us");
  }
  if (!packet.empty() && packet.back().t > t_end) {
    throw std::out_of_range("EkfTracker::accept(): event at t=" + std::to_string(packet.back().t) +
                            " us is later than the packet end " + std::to_string(t_end) + " us");
  }
  if (!is_time_sorted(packet) || (!packet.empty() && packet.front().t < t_event_)) {
    throw std::out_of_range("EkfTracker::accept(): events are not time-sorted or precede the last event");
  }
  ++stats_.packets;
  std::size_t used = 0;
  if (!failed_) {
    const double gate2 = gate_px_ * gate_px_;
    const bool on_only = config_.on_events_only;
    for (const Event& ev : packet) {
      if (on_only && ev.p == 0) continue;  // OFF trail of a moving LED (Config::on_events_only)
      double cx = x_(kPx);
      double cy = x_(kPy);
      if (config_.gate_on_prediction) {
        const double dt = static_cast<double>(ev.t - t_event_) * 1e-6;
        cx += x_(kVx) * dt;
        cy += x_(kVy) * dt;
      }
      const double dx = static_cast<double>(ev.x) - cx;
      const double dy = static_cast<double>(ev.y) - cy;
      if (dx * dx + dy * dy >= gate2) continue;
      process_event(ev);
      ++used;
    }
    if (!x_.allFinite() || !P_.allFinite()) {
      failed_ = true;
      ++stats_.numerical_failures;
    }
  }
  stats_.events_used += used;
  stats_.events_rejected += packet.size() - used;
  if (used > 0) {
    ++stats_.updates;
    unsupported_ = 0;
  } else {
    ++stats_.sparse;
    ++unsupported_;
  }

  if (config_.adaptive_gate && P_(kPx, kPx) < config_.gate_adapt_position_variance_px2 &&
      P_(kPy, kPy) < config_.gate_adapt_position_variance_px2) {
    const double g = std::exp(-config_.gate_adapt_rate_per_s * static_cast<double>(t_end - t_gate_) * 1e-6);
    const double target = config_.gate_axis_factor * std::max(x_(kLambda1), x_(kLambda2));
    gate_px_ = std::max(g * gate_px_ + (1.0 - g) * target, config_.base_gate_px);
  }
  t_gate_ = t_end;
  t_end_ = t_end;
}

BlobEstimate EkfTracker::predict(TimeUs t) const noexcept {
  const double dt = static_cast<double>(t - t_event_) * 1e-6;
  const State x = propagate(x_, dt);
  // Position block of F P F^T + Q |dt|.
  const double ppx = P_(kPx, kPx) + 2.0 * dt * P_(kPx, kVx) + dt * dt * P_(kVx, kVx) + std::abs(dt) * q_diag_(kPx);
  const double ppy = P_(kPy, kPy) + 2.0 * dt * P_(kPy, kVy) + dt * dt * P_(kVy, kVy) + std::abs(dt) * q_diag_(kPy);
  const double pxy = P_(kPx, kPy) + dt * (P_(kPx, kVy) + P_(kVx, kPy)) + dt * dt * P_(kVx, kVy);
  BlobEstimate e;
  e.t = t;
  e.x = x(kPx);
  e.y = x(kPy);
  e.vx = x(kVx);
  e.vy = x(kVy);
  double major = x(kLambda1);
  double minor = x(kLambda2);
  double theta = x(kTheta);
  if (minor > major) {
    std::swap(major, minor);
    theta += 0.5 * kPi;
  }
  e.semi_major = major;
  e.semi_minor = minor;
  e.theta = wrap_axial(theta);
  e.position_std = std::sqrt(max_eigenvalue_2x2(ppx, pxy, ppy));
  e.valid = initialised_ && !failed_ && x.allFinite();
  return e;
}

BlobEstimate EkfTracker::estimate() const noexcept { return predict(t_end_); }

bool EkfTracker::lost() const noexcept {
  if (!initialised_ || failed_) return true;
  if (unsupported_ >= config_.max_unsupported_packets) return true;
  const double var = max_eigenvalue_2x2(P_(kPx, kPx), P_(kPx, kPy), P_(kPy, kPy));
  return var > config_.max_position_std_px * config_.max_position_std_px;
}

}  // namespace evlink::estimator
