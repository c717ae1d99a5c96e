#include "evlink/estimator/blob_measurement.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include <Eigen/LU>
#include <gtest/gtest.h>

#include "evlink/core/error.hpp"
#include "evlink/estimator/manifold.hpp"

namespace evlink::estimator {
namespace {

// Events ~ N(centre, R(θ) diag(a², b²) R(θ)^T), rounded to pixels, at times t0..t0+span.
std::vector<Event> gaussian_events(std::uint64_t seed, std::size_t n, double cx, double cy, double a, double b,
                                   double theta, TimeUs t0, TimeUs span) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Event> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double u = g(rng) * a;
    const double v = g(rng) * b;
    const double x = cx + std::cos(theta) * u - std::sin(theta) * v;
    const double y = cy + std::sin(theta) * u + std::cos(theta) * v;
    const TimeUs t = t0 + static_cast<TimeUs>(span * static_cast<TimeUs>(i) / static_cast<TimeUs>(n));
    out.push_back(make_event(t, static_cast<std::uint16_t>(std::lround(x)), static_cast<std::uint16_t>(std::lround(y)),
                             static_cast<int>(i % 2)));
  }
  return out;
}

// Variance kept, in every principal direction, by a 2-D Gaussian truncated to d² <= c.
double truncated_variance_factor(double c) {
  return 1.0 - 0.5 * c * std::exp(-0.5 * c) / (1.0 - std::exp(-0.5 * c));
}

TEST(BlobMeasurementAxes, ClosedFormEigenDecompositionMatchesRandomMatrices) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> ang(-kPi, kPi);
  std::uniform_real_distribution<double> ev(0.3, 40.0);
  for (int i = 0; i < 2000; ++i) {
    const double th = ang(rng);
    double l1 = ev(rng);
    double l2 = ev(rng);
    if (l2 > l1) std::swap(l1, l2);
    Eigen::Matrix2d r;
    r << std::cos(th), -std::sin(th), std::sin(th), std::cos(th);
    const Eigen::Matrix2d c = r * Eigen::Vector2d(l1, l2).asDiagonal() * r.transpose();
    const EllipseAxes e = ellipse_axes(c, 0.0);
    EXPECT_NEAR(e.l_major, l1, 1e-9 * l1);
    EXPECT_NEAR(e.l_minor, l2, 1e-9 * l1);
    EXPECT_GE(e.theta, -0.5 * kPi);
    EXPECT_LT(e.theta, 0.5 * kPi);
    if (l1 - l2 > 1e-3) {
      EXPECT_NEAR(wrap_axial(e.theta - th), 0.0, 1e-6);
    }
  }
}

TEST(BlobMeasurementMoments, RecoversAKnownGaussian) {
  // GIVEN 200 000 events of a Gaussian blob with σ = (6, 2.5) px at 0.6 rad, all equal weight
  BlobMomentConfig cfg;
  cfg.temporal_decay_per_s = 0.0;
  const BlobMomentEstimator est(cfg);
  const std::vector<Event> ev = gaussian_events(1, 200'000, 400.3, 250.7, 6.0, 2.5, 0.6, 1000, 4000);
  // WHEN measured
  const BlobMeasurement m = est.measure(ev, 5000);
  // THEN centre, axes (1-sigma; pixel rounding adds 1/12 px² per axis, the trimming pass keeps
  // the central d² <= 11.8 of the distribution) and orientation match
  ASSERT_TRUE(m.valid);
  const double f = truncated_variance_factor(cfg.trim_chi2);
  EXPECT_NEAR(m.centre_px.x(), 400.3, 0.05);
  EXPECT_NEAR(m.centre_px.y(), 250.7, 0.05);
  EXPECT_NEAR(m.semi_major_px, std::sqrt((36.0 + 1.0 / 12.0) * f), 0.03);
  EXPECT_NEAR(m.semi_minor_px, std::sqrt((6.25 + 1.0 / 12.0) * f), 0.03);
  EXPECT_NEAR(wrap_axial(m.theta - 0.6), 0.0, 0.01);
  EXPECT_NEAR(m.effective_count, 200'000.0 * (1.0 - std::exp(-0.5 * cfg.trim_chi2)), 200.0);
  // mean age of evenly spread events over [1000, 5000) seen from 5000 is ≈ 2 ms
  EXPECT_NEAR(m.mean_age_s, 0.002, 1e-4);
  // noise model: Cov(μ) ≈ C/N, Var(log λ) ≈ 1/(2N)
  EXPECT_NEAR(m.centre_covariance_px2(0, 0),
              m.covariance_px2(0, 0) / m.effective_count + cfg.centroid_variance_floor_px2, 1e-12);
  EXPECT_NEAR(m.log_axis_variance, 0.5 / m.effective_count + cfg.log_axis_variance_floor, 1e-12);
}

TEST(BlobMeasurementMoments, UntrimmedMomentsAreUnbiased) {
  BlobMomentConfig cfg;
  cfg.temporal_decay_per_s = 0.0;
  cfg.trim_chi2 = std::numeric_limits<double>::infinity();
  const BlobMomentEstimator est(cfg);
  const std::vector<Event> ev = gaussian_events(1, 200'000, 400.3, 250.7, 6.0, 2.5, 0.6, 1000, 4000);
  const BlobMeasurement m = est.measure(ev, 5000);
  ASSERT_TRUE(m.valid);
  EXPECT_NEAR(m.semi_major_px, std::sqrt(36.0 + 1.0 / 12.0), 0.03);
  EXPECT_NEAR(m.semi_minor_px, std::sqrt(6.25 + 1.0 / 12.0), 0.03);
  EXPECT_NEAR(m.effective_count, 200'000.0, 1e-6);
  EXPECT_EQ(m.events_rejected, 0u);
}

TEST(BlobMeasurementMoments, TrimmingRemovesBackgroundNoise) {
  // GIVEN a σ = 3 px blob of 400 events and 8 uniform noise events in a 60 px square, measured
  // without an association gate
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(-30.0, 30.0);
  BlobMomentConfig trimmed;
  trimmed.temporal_decay_per_s = 0.0;
  BlobMomentConfig untrimmed = trimmed;
  untrimmed.trim_chi2 = std::numeric_limits<double>::infinity();
  double err_trimmed = 0.0;
  double err_untrimmed = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<Event> ev = gaussian_events(500 + static_cast<std::uint64_t>(trial), 400, 300, 300, 3.0, 3.0, 0.0, 0, 4000);
    for (int k = 0; k < 8; ++k) {
      ev.push_back(make_event(4000, static_cast<std::uint16_t>(std::lround(300 + u(rng))),
                              static_cast<std::uint16_t>(std::lround(300 + u(rng))), 1));
    }
    const BlobMeasurement a = BlobMomentEstimator(trimmed).measure(ev, 4000);
    const BlobMeasurement b = BlobMomentEstimator(untrimmed).measure(ev, 4000);
    err_trimmed += std::abs(a.semi_major_px - 3.0) + std::abs(a.semi_minor_px - 3.0);
    err_untrimmed += std::abs(b.semi_major_px - 3.0) + std::abs(b.semi_minor_px - 3.0);
  }
  // THEN the trimmed axes stay within ~0.2 px of σ on average, the untrimmed ones are inflated
  EXPECT_LT(err_trimmed / 400.0, 0.2);
  EXPECT_GT(err_untrimmed / 400.0, 0.6);
}

TEST(BlobMeasurementMoments, OrientationIsWithinTheSamplingNoiseOverRandomBlobs) {
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> ang(-kPi, kPi);
  std::uniform_real_distribution<double> pos(100.0, 600.0);
  BlobMomentConfig cfg;
  cfg.temporal_decay_per_s = 0.0;
  const BlobMomentEstimator est(cfg);
  for (int i = 0; i < 200; ++i) {
    const double th = ang(rng);
    const double cx = pos(rng);
    const double cy = pos(rng);
    const std::vector<Event> ev = gaussian_events(100 + static_cast<std::uint64_t>(i), 4000, cx, cy, 5.0, 2.0, th, 0, 4000);
    const BlobMeasurement m = est.measure(ev, 4000);
    ASSERT_TRUE(m.valid);
    EXPECT_LT(std::abs(wrap_axial(m.theta - th)), 5.0 * std::sqrt(m.orientation_variance));
    EXPECT_LT(std::hypot(m.centre_px.x() - cx, m.centre_px.y() - cy), 5.0 * std::sqrt(m.centre_covariance_px2.trace()));
  }
}

TEST(BlobMeasurementMoments, TemporalWeightsFavourRecentEvents) {
  // GIVEN an old cluster at x=100 (t≈0) and a recent one at x=120 (t≈10 ms), equal in size
  BlobMomentConfig cfg;
  cfg.temporal_decay_per_s = 500.0;
  const BlobMomentEstimator est(cfg);
  std::vector<Event> ev = gaussian_events(2, 1000, 100, 300, 2, 2, 0, 0, 100);
  const std::vector<Event> recent = gaussian_events(3, 1000, 120, 300, 2, 2, 0, 10'000, 100);
  ev.insert(ev.end(), recent.begin(), recent.end());
  const BlobMeasurement m = est.measure(ev, 10'100);
  // THEN the weights e^{-β·age} (e^{-5} ≈ 0.0067 for the old cluster) pull the centroid to the recent one
  ASSERT_TRUE(m.valid);
  const double w_old = std::exp(-500.0 * 0.01);
  EXPECT_NEAR(m.centre_px.x(), (100.0 * w_old + 120.0) / (w_old + 1.0), 0.2);
  EXPECT_LT(m.effective_count, 1100.0);
  EXPECT_GT(m.effective_count, 950.0);
}

TEST(BlobMeasurementMoments, GateDropsFarEventsAndCompensatesMotion) {
  // GIVEN a blob moving at +5000 px/s in x over 4 ms, predicted exactly, plus a far outlier cluster
  std::vector<Event> ev;
  std::mt19937_64 rng(4);
  std::normal_distribution<double> g(0.0, 2.0);
  for (int i = 0; i < 4000; ++i) {
    const TimeUs t = i;
    const double x = 300.0 + 5000.0 * 1e-6 * static_cast<double>(t) + g(rng);
    ev.push_back(make_event(t, static_cast<std::uint16_t>(std::lround(x)),
                            static_cast<std::uint16_t>(std::lround(200.0 + g(rng))), 1));
    if (i % 10 == 0) ev.push_back(make_event(t, 500, 500, 0));
  }
  EventGate gate;
  gate.centre_px = Eigen::Vector2d(320.0, 200.0);  // position at t_end = 4000 µs
  gate.velocity_px_per_s = Eigen::Vector2d(5000.0, 0.0);
  gate.information = Eigen::Matrix2d::Identity() / (3.0 * 3.0);
  gate.chi2 = 16.0;
  const BlobMomentEstimator est;
  const BlobMeasurement m = est.measure(ev, 4000, &gate);
  ASSERT_TRUE(m.valid);
  // THEN every outlier is rejected and (almost) no blob event, although the blob spans 20 px
  EXPECT_GE(m.events_rejected, 400u);
  EXPECT_LE(m.events_rejected, 420u);
  // and the centroid sits at the centre at t_end − τ̄
  EXPECT_NEAR(m.centre_px.x(), 320.0 - 5000.0 * m.mean_age_s, 0.3);
}

TEST(BlobMeasurementDegenerate, EmptyAndSingleEventPacketsAreInvalidAndFinite) {
  const BlobMomentEstimator est;
  const BlobMeasurement empty = est.measure({}, 100);
  EXPECT_FALSE(empty.valid);
  EXPECT_EQ(empty.events_used, 0u);
  const std::vector<Event> one{make_event(50, 10, 10, 1)};
  const BlobMeasurement m1 = est.measure(one, 100);
  EXPECT_FALSE(m1.valid);
  EXPECT_TRUE(m1.centre_px.allFinite());
  EXPECT_GT(m1.semi_minor_px, 0.0);
  EXPECT_TRUE(std::isfinite(m1.orientation_variance));
}

TEST(BlobMeasurementDegenerate, AllEventsOnOnePixelGiveTheFloor) {
  const BlobMomentEstimator est;
  std::vector<Event> ev;
  for (int i = 0; i < 500; ++i) ev.push_back(make_event(i, 77, 33, i % 2));
  const BlobMeasurement m = est.measure(ev, 600);
  ASSERT_TRUE(m.valid);
  EXPECT_DOUBLE_EQ(m.centre_px.x(), 77.0);
  EXPECT_DOUBLE_EQ(m.centre_px.y(), 33.0);
  EXPECT_DOUBLE_EQ(m.semi_major_px, 0.5);
  EXPECT_DOUBLE_EQ(m.semi_minor_px, 0.5);
  EXPECT_TRUE(std::isfinite(m.theta));
  EXPECT_DOUBLE_EQ(m.orientation_variance, BlobMomentConfig{}.orientation_variance_max_rad2);
  EXPECT_GT(m.covariance_px2.determinant(), 0.0);
}

TEST(BlobMeasurementDegenerate, AMillionEventsInOnePacket) {
  // GIVEN 10^6 events over one 4 ms packet (many share a timestamp) far from the origin
  const BlobMomentEstimator est;
  const std::vector<Event> ev = gaussian_events(9, 1'000'000, 1100.0, 650.0, 4.0, 3.0, -0.4, 0, 4000);
  const BlobMeasurement m = est.measure(ev, 4000);
  ASSERT_TRUE(m.valid);
  EXPECT_GT(m.events_used, 990'000u);
  EXPECT_EQ(m.events_used + m.events_rejected, 1'000'000u);
  EXPECT_NEAR(m.centre_px.x(), 1100.0, 0.02);
  EXPECT_NEAR(m.centre_px.y(), 650.0, 0.02);
  EXPECT_NEAR(m.semi_major_px, std::sqrt((16.0 + 1.0 / 12.0) * truncated_variance_factor(11.8)), 0.02);
  EXPECT_NEAR(wrap_axial(m.theta + 0.4), 0.0, 0.01);
}

TEST(BlobMeasurementDegenerate, LongPacketsStopAtNegligibleWeight) {
  // Events spread over 100 s with β = 200/s: the oldest weigh e^{-20000} — they must neither
  // underflow into NaN nor count.
  const BlobMomentEstimator est;
  std::vector<Event> ev;
  for (int i = 0; i < 1000; ++i) ev.push_back(make_event(static_cast<TimeUs>(i) * 100'000, 5, 5, 1));
  for (int i = 0; i < 100; ++i) ev.push_back(make_event(100'000'000 + i, 20, 20, 1));
  const BlobMeasurement m = est.measure(ev, 100'000'100);
  ASSERT_TRUE(m.valid);
  EXPECT_NEAR(m.centre_px.x(), 20.0, 1e-6);
  EXPECT_TRUE(m.covariance_px2.allFinite());
}

TEST(BlobMeasurementErrors, UnsortedOrLateEventsThrow) {
  const BlobMomentEstimator est;
  const std::vector<Event> unsorted{make_event(10, 1, 1, 1), make_event(5, 1, 1, 1), make_event(20, 1, 1, 1)};
  EXPECT_THROW((void)est.measure(unsorted, 30), std::out_of_range);
  const std::vector<Event> late{make_event(10, 1, 1, 1), make_event(40, 1, 1, 1)};
  EXPECT_THROW((void)est.measure(late, 30), std::out_of_range);
}

TEST(BlobMeasurementErrors, ConfigIsValidated) {
  BlobMomentConfig c;
  c.variance_floor_px2 = 0.0;
  EXPECT_THROW(BlobMomentEstimator{c}, ConfigError);
  c = {};
  c.temporal_decay_per_s = -1.0;
  try {
    const BlobMomentEstimator e(c);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "temporal_decay_per_s");
    EXPECT_NE(std::string(e.what()).find("1/s"), std::string::npos);
  }
  c = {};
  c.min_events = 1;
  EXPECT_THROW(BlobMomentEstimator{c}, ConfigError);
  c = {};
  c.orientation_variance_max_rad2 = 1e-6;
  EXPECT_THROW(BlobMomentEstimator{c}, ConfigError);
}

}  // namespace
}  // namespace evlink::estimator
