#include "evlink/estimator/blob_measurement.hpp"

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

#include "evlink/core/error.hpp"
#include "evlink/estimator/manifold.hpp"

namespace evlink::estimator {

namespace {

// Older events than this relative weight are dropped: they cannot change a double-precision sum
// of the newer ones, and stopping avoids denormal arithmetic in a very long packet.
constexpr double kNegligibleWeight = 1e-30;

// Events sampled by the first (gate-placing) pass when trimming follows. That pass only places the
// trimming gate (mean and covariance of the events in the association gate): a few hundred events
// fix a blob's centre to a small fraction of a pixel, and the trimming pass then visits every event.
// 256 rather than 1024 takes 10 kb/s packets (~4000 events) from 1.33 to 1.06 visits per event
// (tracker_bench: p50 27.9 → 23.0 µs), without changing any tracking metric of the tests by more
// than their last digit.
constexpr std::size_t kTrimSample = 256;

}  // namespace

EllipseAxes ellipse_axes(const Eigen::Matrix2d& c, double floor_px2) noexcept {
  const double a = c(0, 0);
  const double b = 0.5 * (c(0, 1) + c(1, 0));
  const double d = c(1, 1);
  const double mean = 0.5 * (a + d);
  const double radius = std::hypot(0.5 * (a - d), b);
  EllipseAxes out;
  out.l_major = std::max(mean + radius, floor_px2);
  out.l_minor = std::max(mean - radius, floor_px2);
  // atan2(0, 0) = 0: a circle reports θ = 0.
  out.theta = wrap_axial(0.5 * std::atan2(2.0 * b, a - d));
  return out;
}

BlobMomentEstimator::BlobMomentEstimator(const Config& config) : config_(config) {
  require(std::isfinite(config.temporal_decay_per_s) && config.temporal_decay_per_s >= 0.0,
          "temporal_decay_per_s", "must be finite and >= 0 (1/s)");
  require(std::isfinite(config.variance_floor_px2) && config.variance_floor_px2 > 0.0,
          "variance_floor_px2", "must be finite and > 0 (px^2)");
  require(std::isfinite(config.off_event_weight) && config.off_event_weight >= 0.0 &&
              config.off_event_weight <= 1.0,
          "off_event_weight", "must be in [0, 1] (relative weight)");
  require(config.min_events >= 2, "min_events", "must be >= 2 (events)");
  require(std::isfinite(config.min_effective_count) && config.min_effective_count >= 1.0,
          "min_effective_count", "must be finite and >= 1 (events)");
  require(config.trim_chi2 > 0.0 && !std::isnan(config.trim_chi2), "trim_chi2",
          "must be > 0 (dimensionless; +inf disables trimming)");
  require(std::isfinite(config.centroid_variance_floor_px2) && config.centroid_variance_floor_px2 >= 0.0,
          "centroid_variance_floor_px2", "must be finite and >= 0 (px^2)");
  require(std::isfinite(config.log_axis_variance_floor) && config.log_axis_variance_floor >= 0.0,
          "log_axis_variance_floor", "must be finite and >= 0 (dimensionless)");
  require(std::isfinite(config.orientation_variance_floor_rad2) && config.orientation_variance_floor_rad2 > 0.0,
          "orientation_variance_floor_rad2", "must be finite and > 0 (rad^2)");
  require(std::isfinite(config.orientation_variance_max_rad2) &&
              config.orientation_variance_max_rad2 >= config.orientation_variance_floor_rad2,
          "orientation_variance_max_rad2", "must be finite and >= orientation_variance_floor_rad2 (rad^2)");
  decay_.beta_per_us = config.temporal_decay_per_s * 1e-6;
  for (std::size_t i = 0; i < decay_.fine.size(); ++i) {
    decay_.fine[i] = std::exp(-decay_.beta_per_us * static_cast<double>(i));
    decay_.coarse[i] = std::exp(-decay_.beta_per_us * static_cast<double>(i << kDecayTableShift));
  }
}

namespace {

// Weighted sums of one pass over a packet, relative to an origin near the blob.
struct MomentSums {
  double sw = 0, sw2 = 0, swx = 0, swy = 0, swxx = 0, swxy = 0, swyy = 0, swage = 0;
  std::size_t used = 0;
  std::size_t seen = 0;
};

// Elliptical gate around c(t_j) = (ox, oy) − v·(t_end − t_j) with information G; g01 is
// G(0, 1) + G(1, 0). chi2 = +inf (or G = 0) accepts every event.
struct PassGate {
  double vx_per_us = 0, vy_per_us = 0;
  double g00 = 0, g01 = 0, g11 = 0;
  double chi2 = std::numeric_limits<double>::infinity();
  double off_weight = 1.0;  // factor on the weight of OFF events
};

// One pass, newest first (so that a very long packet can stop at negligible weights), over
// every stride-th event. w_j = exp(−β·age_j) comes from the two decay tables for ages below
// kDecayTableSpan µs (every 4 ms packet): no exp() and no loop-carried dependency per event.
// Returns false when the visited events are not time-sorted.
bool accumulate(EventSpan events, TimeUs t_end, double ox, double oy, const BlobMomentEstimator::DecayTables& decay,
                const PassGate& gate, std::size_t stride, MomentSums& out) noexcept {
  // Everything lives in locals: stores through `out` (size_t counters may alias the int64
  // timestamps, doubles the gate) would otherwise force a reload of every field per event.
  const double vx = gate.vx_per_us;
  const double vy = gate.vy_per_us;
  const double g00 = gate.g00;
  const double g01 = gate.g01;
  const double g11 = gate.g11;
  const double chi2 = gate.chi2;
  const double pol_weight[2] = {gate.off_weight, 1.0};  // OFF, ON
  const double* lo = decay.fine.data();
  const double* hi = decay.coarse.data();
  constexpr auto kSpan = static_cast<std::uint64_t>(BlobMomentEstimator::kDecayTableSpan);
  constexpr unsigned kShift = BlobMomentEstimator::kDecayTableShift;
  constexpr std::uint64_t kMask = (std::uint64_t{1} << kShift) - 1;
  double sw = 0, sw2 = 0, swx = 0, swy = 0, swxx = 0, swxy = 0, swyy = 0, swage = 0;
  std::size_t used = 0;
  std::size_t seen = 0;
  bool sorted = true;
  TimeUs t_prev = t_end;
  for (std::size_t left = events.size(); left > 0; left = left > stride ? left - stride : 0) {
    const Event& e = events[left - 1];
    if (e.t > t_prev) {
      sorted = false;
      break;
    }
    t_prev = e.t;
    const auto age_i = static_cast<std::uint64_t>(t_end - e.t);
    double w;
    if (age_i < kSpan) {
      w = hi[age_i >> kShift] * lo[age_i & kMask];
    } else {
      w = std::exp(-decay.beta_per_us * static_cast<double>(age_i));
      if (w < kNegligibleWeight) break;
    }
    // Branch-free from here on: the gate decision and the polarity are data-dependent (ON and OFF
    // events interleave, the trimming gate cuts the blob's tails at random), and a mispredicted
    // branch per few events cost more than the whole accumulation. A rejected event adds w·0 = +0
    // to every sum, which leaves it bit-identical to skipping the event.
    w *= pol_weight[e.p != 0 ? 1 : 0];
    const bool weighted = (e.p != 0) | (w != 0.0);  // OFF events at weight 0: neither used nor rejected
    const double age_us = static_cast<double>(age_i);
    const double dx = static_cast<double>(e.x) - ox;
    const double dy = static_cast<double>(e.y) - oy;
    const double rx = dx + vx * age_us;
    const double ry = dy + vy * age_us;
    const bool inside = weighted & !(g00 * rx * rx + g01 * rx * ry + g11 * ry * ry > chi2);  // NaN d² passes, as before
    seen += weighted ? 1U : 0U;
    used += inside ? 1U : 0U;
    const double wu = inside ? w : 0.0;
    sw += wu;
    sw2 += wu * wu;
    swx += wu * dx;
    swy += wu * dy;
    swxx += wu * dx * dx;
    swxy += wu * dx * dy;
    swyy += wu * dy * dy;
    swage += wu * age_us;
  }
  out.sw = sw;
  out.sw2 = sw2;
  out.swx = swx;
  out.swy = swy;
  out.swxx = swxx;
  out.swxy = swxy;
  out.swyy = swyy;
  out.swage = swage;
  out.used = used;
  out.seen = seen;
  return sorted;
}

// Mean (relative to the origin) and covariance of the sums; requires used > 0.
void moments_of(const MomentSums& s, double& mx, double& my, Eigen::Matrix2d& c) noexcept {
  const double inv = 1.0 / s.sw;
  mx = s.swx * inv;
  my = s.swy * inv;
  c(0, 0) = std::max(s.swxx * inv - mx * mx, 0.0);
  c(1, 1) = std::max(s.swyy * inv - my * my, 0.0);
  c(0, 1) = c(1, 0) = s.swxy * inv - mx * my;
}

}  // namespace

BlobMeasurement BlobMomentEstimator::measure(EventSpan events, TimeUs t_end, const EventGate* gate) const {
  BlobMeasurement out;
  out.t = t_end;
  if (events.empty()) return out;
  if (events.back().t > t_end) {
    throw std::out_of_range("blob measurement: event at t=" + std::to_string(events.back().t) +
                            " us is later than the packet end " + std::to_string(t_end) + " us");
  }

  // Coordinates are taken relative to an origin near the blob so that the one-pass second
  // moments do not cancel catastrophically (pixel coordinates reach 1280, variances are ~10).
  const double ox = gate != nullptr ? gate->centre_px.x() : static_cast<double>(events.back().x);
  const double oy = gate != nullptr ? gate->centre_px.y() : static_cast<double>(events.back().y);
  PassGate first;
  first.off_weight = config_.off_event_weight;
  if (gate != nullptr) {
    first.vx_per_us = gate->velocity_px_per_s.x() * 1e-6;
    first.vy_per_us = gate->velocity_px_per_s.y() * 1e-6;
    first.g00 = gate->information(0, 0);
    first.g01 = gate->information(0, 1) + gate->information(1, 0);
    first.g11 = gate->information(1, 1);
    first.chi2 = gate->chi2;
  }
  // With trimming the first pass only has to place the trimming gate, so a long packet is
  // sampled (every stride-th event, ~kTrimSample in all); the trimming pass visits every event.
  const bool trim = std::isfinite(config_.trim_chi2);
  const std::size_t stride = trim ? std::max<std::size_t>(1, events.size() / kTrimSample) : 1;
  MomentSums sums;
  bool sorted = accumulate(events, t_end, ox, oy, decay_, first, stride, sums);
  if (sorted && stride > 1 && sums.used < config_.min_events) {
    sums = MomentSums{};  // too few in the sample: measure on every event, untrimmed
    sorted = accumulate(events, t_end, ox, oy, decay_, first, 1, sums);
  }
  if (!sorted) {
    throw std::out_of_range("blob measurement: events are not time-sorted (packet ending at " +
                            std::to_string(t_end) + " us)");
  }
  out.events_rejected = sums.seen - sums.used;
  double mx = 0.0;
  double my = 0.0;
  Eigen::Matrix2d c = Eigen::Matrix2d::Zero();
  if (sums.used > 0) moments_of(sums, mx, my, c);

  // Trimming pass: the association gate is as wide as the prediction is uncertain, and the few
  // background events it lets in dominate the second moments (a noise event 15 px out weighs as
  // much as 25 blob events at 3 px). Re-gate around the measured blob itself, placed at each
  // event's time with the gate's velocity, and measure again.
  if (trim && sums.used >= config_.min_events) {
    Eigen::Matrix2d ct = c;
    ct.diagonal().array() += config_.variance_floor_px2;
    const Eigen::Matrix2d info = ct.ldlt().solve(Eigen::Matrix2d::Identity());
    const double tbar_age_us = sums.swage / sums.sw;
    PassGate second;
    second.off_weight = config_.off_event_weight;
    second.vx_per_us = first.vx_per_us;
    second.vy_per_us = first.vy_per_us;
    second.g00 = info(0, 0);
    second.g01 = info(0, 1) + info(1, 0);
    second.g11 = info(1, 1);
    second.chi2 = config_.trim_chi2;
    // The measured centroid is the centre at t_end − τ̄; the gate's origin is the centre at t_end.
    const double cx = ox + mx + first.vx_per_us * tbar_age_us;
    const double cy = oy + my + first.vy_per_us * tbar_age_us;
    MomentSums trimmed;
    if (!accumulate(events, t_end, cx, cy, decay_, second, 1, trimmed)) {
      throw std::out_of_range("blob measurement: events are not time-sorted (packet ending at " +
                              std::to_string(t_end) + " us)");
    }
    if (trimmed.used > 0) {
      out.events_rejected = trimmed.seen - trimmed.used;
      sums = trimmed;
      moments_of(sums, mx, my, c);
      mx += cx - ox;
      my += cy - oy;
    }
  } else if (stride > 1) {
    // Not trimmed after a sampled pass: the counts must describe the whole packet.
    sums = MomentSums{};
    (void)accumulate(events, t_end, ox, oy, decay_, first, 1, sums);
    out.events_rejected = sums.seen - sums.used;
    if (sums.used > 0) moments_of(sums, mx, my, c);
  }
  out.events_used = sums.used;
  if (sums.used == 0) return out;

  const EllipseAxes axes = ellipse_axes(c, config_.variance_floor_px2);
  const double n_eff = sums.sw * sums.sw / sums.sw2;
  out.effective_count = n_eff;
  out.mean_age_s = sums.swage / sums.sw * 1e-6;
  out.centre_px = Eigen::Vector2d(ox + mx, oy + my);
  // Rebuild C_e from the floored eigenvalues so that it is positive definite.
  const double ct = std::cos(axes.theta);
  const double st = std::sin(axes.theta);
  Eigen::Matrix2d rot;
  rot << ct, -st, st, ct;
  out.covariance_px2 = rot * Eigen::Vector2d(axes.l_major, axes.l_minor).asDiagonal() * rot.transpose();
  out.semi_major_px = std::sqrt(axes.l_major);
  out.semi_minor_px = std::sqrt(axes.l_minor);
  out.theta = axes.theta;

  out.centre_covariance_px2 = out.covariance_px2 / n_eff +
                              config_.centroid_variance_floor_px2 * Eigen::Matrix2d::Identity();
  out.log_axis_variance = 0.5 / n_eff + config_.log_axis_variance_floor;
  const double split = axes.l_major - axes.l_minor;
  double var_theta = config_.orientation_variance_max_rad2;
  if (split > 0.0) var_theta = axes.l_major * axes.l_minor / (n_eff * split * split);
  out.orientation_variance =
      std::clamp(var_theta, config_.orientation_variance_floor_rad2, config_.orientation_variance_max_rad2);

  out.valid = sums.used >= config_.min_events && n_eff >= config_.min_effective_count;
  return out;
}

}  // namespace evlink::estimator
