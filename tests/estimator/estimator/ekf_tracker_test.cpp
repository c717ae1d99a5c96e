#include "evlink/estimator/ekf_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "evlink/core/error.hpp"
#include "testing/blob_generator.hpp"

namespace evlink::estimator {
namespace {

using evlink::testing::BlobPath;
using evlink::testing::BlobSpec;
using evlink::testing::BlobStream;
using evlink::testing::blob_truth;
using evlink::testing::generate_blob_events;
using evlink::testing::score_track;
using evlink::testing::TrackScore;
using State = EkfTracker::State;

constexpr TimeUs kPacketUs = 4000;
constexpr int kNumTrials = 1000;

State random_state(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> pos(100.0, 600.0);
  std::uniform_real_distribution<double> vel(-5000.0, 5000.0);
  std::uniform_real_distribution<double> lam(0.8, 8.0);
  std::uniform_real_distribution<double> ang(-3.0, 3.0);
  std::uniform_real_distribution<double> off(-3.0, 3.0);
  State x;
  x << pos(rng), pos(rng), vel(rng), vel(rng), lam(rng), lam(rng), ang(rng), off(rng), off(rng), off(rng);
  return x;
}

TEST(EkfJacobians, WhitenedResidualMatchesCentralDifferences) {
  std::mt19937_64 rng(41);
  std::normal_distribution<double> g(0.0, 4.0);
  for (int trial = 0; trial < kNumTrials; ++trial) {
    const State x = random_state(rng);
    const Eigen::Vector2d e(x(EkfTracker::kPx) + g(rng), x(EkfTracker::kPy) + g(rng));
    const int sigma = trial % 2 == 0 ? 1 : -1;
    EkfTracker::ResidualJacobian J;
    (void)EkfTracker::whitened_residual(x, e, sigma, &J);
    for (int k = 0; k < EkfTracker::kDim; ++k) {
      const double h = 1e-6 * std::max(1.0, std::abs(x(k)));
      State xp = x;
      State xm = x;
      xp(k) += h;
      xm(k) -= h;
      const Eigen::Vector2d num =
          (EkfTracker::whitened_residual(xp, e, sigma) - EkfTracker::whitened_residual(xm, e, sigma)) / (2.0 * h);
      EXPECT_LT((num - J.col(k)).norm(), 1e-6 * (1.0 + num.norm())) << "column " << k << " trial " << trial;
    }
  }
}

TEST(EkfJacobians, ShapeStatisticMatchesCentralDifferences) {
  std::mt19937_64 rng(43);
  std::normal_distribution<double> g(0.0, 3.0);
  for (int trial = 0; trial < kNumTrials; ++trial) {
    const State x = random_state(rng);
    std::vector<Eigen::Vector2d> u(10);
    for (Eigen::Vector2d& uj : u) uj = Eigen::Vector2d(g(rng), g(rng));
    EkfTracker::ShapeJacobian J;
    (void)EkfTracker::shape_statistic(x, u, &J);
    for (int k = 0; k < EkfTracker::kDim; ++k) {
      const double h = 1e-6 * std::max(1.0, std::abs(x(k)));
      State xp = x;
      State xm = x;
      xp(k) += h;
      xm(k) -= h;
      const double num = (EkfTracker::shape_statistic(xp, u) - EkfTracker::shape_statistic(xm, u)) / (2.0 * h);
      EXPECT_NEAR(num, J(0, k), 1e-6 * (1.0 + std::abs(num))) << "column " << k;
    }
  }
}

TEST(EkfModel, WhitenedResidualOfAMatchingBlobIsStandardNormal) {
  // GIVEN events drawn from exactly the blob the state describes
  std::mt19937_64 rng(47);
  std::normal_distribution<double> g(0.0, 1.0);
  State x = State::Zero();
  x << 200, 100, 0, 0, 4.0, 1.5, 0.7, 0, 0.5, -0.3;
  double sum_sq = 0.0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double a = g(rng) * 4.0;
    const double b = g(rng) * 1.5;
    const Eigen::Vector2d e(200 + 0.5 + std::cos(0.7) * a - std::sin(0.7) * b,
                            100 - 0.3 + std::sin(0.7) * a + std::cos(0.7) * b);
    const Eigen::Vector2d y = EkfTracker::whitened_residual(x, e, +1);
    sum_sq += y.squaredNorm();
    mean += y;
  }
  // THEN y ~ N(0, I_2): E||y||² = 2, the χ²_2 the shape statistic relies on
  EXPECT_NEAR(sum_sq / n, 2.0, 0.06);
  EXPECT_LT((mean / n).norm(), 0.03);
}

TEST(EkfModel, PropagateIsConstantVelocityAndRate) {
  State x = State::Zero();
  x << 10, 20, 100, -50, 3, 2, 0.1, 2.0, 0, 0;
  const State y = EkfTracker::propagate(x, 0.01);
  EXPECT_DOUBLE_EQ(y(EkfTracker::kPx), 11.0);
  EXPECT_DOUBLE_EQ(y(EkfTracker::kPy), 19.5);
  EXPECT_DOUBLE_EQ(y(EkfTracker::kTheta), 0.12);
  EXPECT_DOUBLE_EQ(y(EkfTracker::kLambda1), 3.0);
}

BlobEstimate initial_from(const BlobSpec& spec) {
  const evlink::testing::BlobTruth g = blob_truth(spec, spec.t0);
  BlobEstimate e;
  e.t = spec.t0;
  e.x = g.x + 1.0;
  e.y = g.y - 1.0;
  e.semi_major = e.semi_minor = 0.5 * (g.semi_major + g.semi_minor) * 1.3;
  e.valid = true;
  return e;
}

struct TrackCase {
  BlobPath path;
  double speed;
  bool spin_dot;  // AEB "spin-dot" P0/Q instead of "car"
  double rmse_bound_px;
};

class EkfTracking : public ::testing::TestWithParam<TrackCase> {};

TEST_P(EkfTracking, MovingBlinkingBlob) {
  const TrackCase c = GetParam();
  BlobSpec spec;
  spec.seed = 17;
  spec.path = c.path;
  spec.speed_px_per_s = c.speed;
  spec.x0 = 150.0;
  spec.y0 = 150.0;
  spec.heading_rad = 0.45;
  spec.duration_us = c.path == BlobPath::kLine ? std::min<TimeUs>(300'000, static_cast<TimeUs>(1.0e6 * 900.0 / c.speed))
                                               : 300'000;
  const BlobStream stream = generate_blob_events(spec);
  EkfTracker ekf(c.spin_dot ? EkfTrackerConfig::spin_dot() : EkfTrackerConfig::car());
  ekf.reset(initial_from(spec));
  const TrackScore score = score_track(ekf, spec, stream.events, kPacketUs, 10);
  std::printf("[ metric ] ekf %s %s %5.0f px/s: rmse %.3f px, max %.3f px, axis rmse %.3f px, lost %d\n",
              c.spin_dot ? "spin-dot" : "car     ", c.path == BlobPath::kLine ? "line  " : "circle", c.speed,
              score.rmse_px, score.max_error_px, score.axis_rmse_px, score.lost ? 1 : 0);
  EXPECT_TRUE(score.all_finite);
  EXPECT_LT(score.rmse_px, c.rmse_bound_px);
}

// Bounds: about 1.5× the RMSE measured with these seeds. The "car" P0/Q (velocity σ 22 px/s,
// Q_v 1000 px²/s³) lags at 5000 px/s and cannot follow 10 000 px/s at all (CarConfigLosesFastBlobs);
// "spin-dot" follows every case.
INSTANTIATE_TEST_SUITE_P(
    Speeds, EkfTracking,
    ::testing::Values(TrackCase{BlobPath::kLine, 1000.0, false, 0.9}, TrackCase{BlobPath::kLine, 5000.0, false, 4.5},
                      TrackCase{BlobPath::kCircle, 1000.0, false, 0.9}, TrackCase{BlobPath::kCircle, 5000.0, false, 6.0},
                      TrackCase{BlobPath::kLine, 1000.0, true, 0.7}, TrackCase{BlobPath::kLine, 5000.0, true, 0.7},
                      TrackCase{BlobPath::kLine, 10000.0, true, 0.7}, TrackCase{BlobPath::kCircle, 1000.0, true, 0.7},
                      TrackCase{BlobPath::kCircle, 5000.0, true, 0.8}, TrackCase{BlobPath::kCircle, 10000.0, true, 1.8}));

TEST(EkfTracking, CarConfigLosesFastBlobs) {
  // GIVEN the default ("car") configuration and a blob crossing the sensor at 10 000 px/s
  BlobSpec spec;
  spec.seed = 17;
  spec.speed_px_per_s = 10000.0;
  spec.x0 = 150.0;
  spec.y0 = 150.0;
  spec.heading_rad = 0.45;
  spec.duration_us = 90'000;
  const BlobStream stream = generate_blob_events(spec);
  EkfTracker ekf;
  ekf.reset(initial_from(spec));
  const TrackScore score = score_track(ekf, spec, stream.events, kPacketUs, 10);
  // THEN its small velocity prior and process noise let the blob run out of the 10 px gate
  std::printf("[ metric ] ekf car line 10000 px/s: rmse %.1f px\n", score.rmse_px);
  EXPECT_GT(score.rmse_px, 20.0);
}

TEST(EkfDegenerate, EmptyOneEventAndOnePixelPacketsStayFinite) {
  EkfTracker ekf;
  BlobEstimate init;
  init.x = 100;
  init.y = 100;
  init.semi_major = init.semi_minor = 3;
  ekf.reset(init);
  ekf.accept({}, 4000);
  const std::vector<Event> one{make_event(5000, 101, 99, 1)};
  ekf.accept(one, 8000);
  std::vector<Event> pixel;
  for (int i = 0; i < 5000; ++i) pixel.push_back(make_event(8000 + i / 2, 100, 100, i % 2));
  ekf.accept(pixel, 12'000);
  const BlobEstimate e = ekf.estimate();
  EXPECT_TRUE(std::isfinite(e.x) && std::isfinite(e.y) && std::isfinite(e.theta) && std::isfinite(e.position_std));
  EXPECT_GE(e.semi_minor, ekf.config().min_axis_px);
  EXPECT_GE(e.semi_major, e.semi_minor);
  EXPECT_TRUE(e.valid);
  EXPECT_EQ(ekf.stats().sparse, 1u);
}

TEST(EkfGate, EventsOutsideTheGateAreIgnoredAndSupportIsCounted) {
  EkfTracker::Config cfg;
  cfg.max_unsupported_packets = 3;
  EkfTracker ekf(cfg);
  BlobEstimate init;
  init.x = 100;
  init.y = 100;
  ekf.reset(init);
  const std::vector<Event> far{make_event(100, 300, 300, 1), make_event(200, 100, 150, 0)};
  for (int k = 1; k <= 3; ++k) {
    std::vector<Event> p = far;
    for (Event& e : p) e.t += 4000 * (k - 1);
    ekf.accept(p, 4000 * k);
  }
  EXPECT_EQ(ekf.stats().events_used, 0u);
  EXPECT_EQ(ekf.stats().events_rejected, 6u);
  EXPECT_TRUE(ekf.lost());
  EXPECT_NEAR(ekf.estimate().x, 100.0, 1e-9);
}

TEST(EkfGate, OnEventsOnlyIgnoresOffEventsAndHoldsTheOffsetAtZero) {
  // GIVEN a blinking blob (ON and OFF events, seeded) and two EKFs, one with the ON-only policy
  BlobSpec spec;
  spec.speed_px_per_s = 0.0;
  spec.duration_us = 40'000;
  const BlobStream stream = generate_blob_events(spec);
  const auto off_count = static_cast<std::uint64_t>(
      std::count_if(stream.events.begin(), stream.events.end(), [](const Event& e) { return e.p == 0; }));
  ASSERT_GT(off_count, 100u);
  EkfTracker::Config cfg;
  cfg.on_events_only = true;
  EkfTracker on_only(cfg);
  EkfTracker both;
  on_only.reset(initial_from(spec));
  both.reset(initial_from(spec));
  (void)score_track(on_only, spec, stream.events, kPacketUs, 0);
  (void)score_track(both, spec, stream.events, kPacketUs, 0);
  // THEN no OFF event is used, d stays exactly 0, and the blob is still tracked
  EXPECT_LE(on_only.stats().events_used + off_count, both.stats().events_used + both.stats().events_rejected);
  EXPECT_GE(on_only.stats().events_rejected, off_count);
  EXPECT_EQ(on_only.state()(EkfTracker::kDx), 0.0);
  EXPECT_EQ(on_only.state()(EkfTracker::kDy), 0.0);
  EXPECT_FALSE(on_only.lost());
  EXPECT_NEAR(on_only.estimate().x, spec.x0, 1.0);
  EXPECT_NEAR(on_only.estimate().y, spec.y0, 1.0);
}

TEST(EkfGate, AdaptiveGateNeverFallsBelowTheBase) {
  BlobSpec spec;
  spec.speed_px_per_s = 0.0;
  spec.sigma_major_px = 6.0;
  spec.sigma_minor_px = 5.0;
  spec.duration_us = 400'000;
  const BlobStream stream = generate_blob_events(spec);
  EkfTracker ekf;
  ekf.reset(initial_from(spec));
  (void)score_track(ekf, spec, stream.events, kPacketUs, 0);
  // THEN a large blob widens the gate (slowly) towards 2.5·max(λ) ≈ 15 px, never below 10 px
  EXPECT_GT(ekf.gate_px(), ekf.config().base_gate_px);
  EXPECT_LE(ekf.gate_px(), ekf.config().gate_axis_factor * std::max(ekf.state()(EkfTracker::kLambda1),
                                                                     ekf.state()(EkfTracker::kLambda2)));
}

TEST(EkfErrors, MisuseThrowsAndConfigIsValidated) {
  EkfTracker ekf;
  EXPECT_THROW(ekf.accept({}, 10), std::logic_error);
  BlobEstimate init;
  init.t = 1000;
  ekf.reset(init);
  EXPECT_THROW(ekf.accept({}, 999), std::out_of_range);
  const std::vector<Event> unsorted{make_event(1500, 0, 0, 1), make_event(1200, 0, 0, 1)};
  EXPECT_THROW(ekf.accept(unsorted, 2000), std::out_of_range);
  const std::vector<Event> late{make_event(2500, 0, 0, 1)};
  EXPECT_THROW(ekf.accept(late, 2000), std::out_of_range);
  EXPECT_EQ(ekf.stats().packets, 0u);
  EXPECT_EQ(ekf.name(), "ekf");
  EkfTracker::Config c;
  c.ring_length = 0;
  EXPECT_THROW(EkfTracker{c}, ConfigError);
  c = {};
  c.initial_variance[3] = 0.0;
  try {
    const EkfTracker t(c);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "initial_variance");
  }
}

}  // namespace
}  // namespace evlink::estimator
