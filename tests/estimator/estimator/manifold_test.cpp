#include "evlink/estimator/manifold.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "evlink/estimator/blob_state.hpp"

namespace evlink::estimator {
namespace {

constexpr int kNumTrials = 2000;
constexpr double kTolerance = 1e-9;

using M5 = RnS1Manifold<5>;
using V5 = M5::Point;

V5 random_point(std::mt19937_64& rng, double period) {
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  std::uniform_real_distribution<double> a(-0.5 * period, 0.5 * period);
  V5 x;
  for (int i = 0; i < 5; ++i) x(i) = u(rng);
  x(3) = a(rng);
  return x;
}

// Distance on the manifold that treats the angle modulo its period.
double manifold_distance(const M5& m, const V5& a, const V5& b) { return m.minus(a, b).norm(); }

TEST(ManifoldWrap, WrapAngleLandsInHalfOpenInterval) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1e3, 1e3);
  for (int i = 0; i < kNumTrials; ++i) {
    const double a = u(rng);
    const double w = wrap_angle(a);
    EXPECT_GE(w, -kPi);
    EXPECT_LT(w, kPi);
    // Same angle: differs by a whole number of turns.
    const double turns = (a - w) / kTwoPi;
    EXPECT_NEAR(turns, std::round(turns), 1e-9);
    const double x = wrap_axial(a);
    EXPECT_GE(x, -0.5 * kPi);
    EXPECT_LT(x, 0.5 * kPi);
    const double halves = (a - x) / kPi;
    EXPECT_NEAR(halves, std::round(halves), 1e-9);
  }
}

TEST(ManifoldWrap, EndPointsMapToTheLowerEnd) {
  EXPECT_DOUBLE_EQ(wrap_angle(kPi), -kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(-kPi), -kPi);
  EXPECT_DOUBLE_EQ(wrap_axial(0.5 * kPi), -0.5 * kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(0.0), 0.0);
  EXPECT_NEAR(wrap_angle(3 * kTwoPi + 0.25), 0.25, 1e-12);
  // −1e-17 + π rounds to π: the result may be 0 but must stay in range.
  EXPECT_NEAR(wrap_angle(-1e-17), 0.0, 1e-16);
  EXPECT_GE(wrap_angle(std::nextafter(kPi, 0.0)), -kPi);
  EXPECT_LT(wrap_angle(std::nextafter(kPi, 0.0)), kPi);
  EXPECT_LT(wrap_angle(std::nextafter(-kPi, 0.0) - 1e-300), kPi);
}

class ManifoldAxioms : public ::testing::TestWithParam<double> {};

TEST_P(ManifoldAxioms, HoldOverRandomTrials) {
  const double period = GetParam();
  const M5 m(3, period);
  std::mt19937_64 rng(period > 4.0 ? 11 : 13);
  std::uniform_real_distribution<double> du(-20.0, 20.0);
  std::uniform_real_distribution<double> dtheta(-0.4999 * period, 0.4999 * period);
  for (int i = 0; i < kNumTrials; ++i) {
    const V5 x = random_point(rng, period);
    const V5 y = random_point(rng, period);
    V5 d;
    for (int k = 0; k < 5; ++k) d(k) = du(rng);
    d(3) = dtheta(rng);

    // plus(x, 0) = x
    EXPECT_LT(manifold_distance(m, m.plus(x, V5::Zero()), x), kTolerance);
    // plus(x, minus(y, x)) = y
    EXPECT_LT(manifold_distance(m, m.plus(x, m.minus(y, x)), y), kTolerance);
    // minus(plus(x, d), x) = d for |d_θ| < period/2
    EXPECT_LT((m.minus(m.plus(x, d), x) - d).norm(), kTolerance);
    // minus(x, x) = 0
    EXPECT_LT(m.minus(x, x).norm(), kTolerance);
    // shortest difference
    const V5 diff = m.minus(y, x);
    EXPECT_LE(std::abs(diff(3)), 0.5 * period + 1e-12);
    // plus keeps the point canonical
    const V5 p = m.plus(x, d);
    EXPECT_GE(p(3), -0.5 * period);
    EXPECT_LT(p(3), 0.5 * period);
    // antisymmetry away from the half-period ambiguity
    if (std::abs(std::abs(diff(3)) - 0.5 * period) > 1e-6) {
      EXPECT_LT((m.minus(x, y) + diff).norm(), kTolerance);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Periods, ManifoldAxioms, ::testing::Values(kTwoPi, kPi));

TEST(ManifoldAxioms, EuclideanHasNoWrap) {
  const RnS1Manifold<3> m;
  EXPECT_FALSE(m.has_angle());
  const Eigen::Vector3d x(1.0, 3.0, -3.0);
  const Eigen::Vector3d y(0.0, -3.0, 3.0);
  EXPECT_LT((m.minus(y, x) - (y - x)).norm(), 1e-15);
  EXPECT_LT((m.plus(x, Eigen::Vector3d(0, 10, 10)) - Eigen::Vector3d(1, 13, 7)).norm(), 1e-15);
}

TEST(ManifoldAxioms, MinusAcrossTheWrapIsShort) {
  // GIVEN two angles either side of ±π
  const RnS1Manifold<1> m(0, kTwoPi);
  const Eigen::Matrix<double, 1, 1> a(kPi - 0.1);
  const Eigen::Matrix<double, 1, 1> b(-kPi + 0.1);
  // THEN the difference is 0.2, not 2π − 0.2
  EXPECT_NEAR(m.minus(b, a)(0), 0.2, 1e-12);
  EXPECT_NEAR(m.minus(a, b)(0), -0.2, 1e-12);
}

TEST(ManifoldWeightedMean, EuclideanEqualsWeightedSumWithNegativeWeights) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  const RnS1Manifold<4> m;
  for (int trial = 0; trial < kNumTrials; ++trial) {
    Eigen::Matrix<double, 4, 9> pts;
    for (int c = 0; c < 9; ++c)
      for (int r = 0; r < 4; ++r) pts(r, c) = u(rng);
    Eigen::Matrix<double, 9, 1> w;
    w.setConstant(0.25);
    w(0) = 1.0 - 8 * 0.25;  // −1: the scaled-UKF central weight is negative
    const Eigen::Vector4d start = pts.col(0);
    const Eigen::Vector4d mean = weighted_mean(m, pts, w, start);
    const Eigen::Vector4d expected = pts * w;
    EXPECT_LT((mean - expected).norm(), 1e-9);
  }
}

TEST(ManifoldWeightedMean, AngleMeanIsAFixedPointAndIgnoresTheWrap) {
  // GIVEN sigma-point-like clusters of angles around a random centre, often straddling ±π, and
  // weights with a negative centre weight
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> centre(-kPi, kPi);
  std::uniform_real_distribution<double> spread(-0.8, 0.8);
  const RnS1Manifold<2> m(1, kTwoPi);
  for (int trial = 0; trial < kNumTrials; ++trial) {
    const double c = centre(rng);
    Eigen::Matrix<double, 2, 5> pts;
    Eigen::Matrix<double, 2, 5> unwrapped;
    for (int k = 0; k < 5; ++k) {
      const double off = spread(rng);
      unwrapped(0, k) = spread(rng);
      unwrapped(1, k) = c + off;
      pts(0, k) = unwrapped(0, k);
      pts(1, k) = wrap_angle(c + off);
    }
    Eigen::Matrix<double, 5, 1> w;
    w << -0.5, 0.375, 0.375, 0.375, 0.375;
    const Eigen::Vector2d start = pts.col(0);
    const Eigen::Vector2d mean = weighted_mean(m, pts, w, start);
    // THEN Σ w_i minus(y_i, μ) = 0 ...
    Eigen::Vector2d residual = Eigen::Vector2d::Zero();
    for (int k = 0; k < 5; ++k) {
      const Eigen::Vector2d yk = pts.col(k);
      residual += w(k) * m.minus(yk, mean);
    }
    EXPECT_LT(residual.norm(), 1e-9);
    // ... and μ is the arithmetic mean of the unwrapped angles, wrapped
    const Eigen::Vector2d expected = unwrapped * w;
    EXPECT_NEAR(mean(0), expected(0), 1e-9);
    EXPECT_NEAR(m.minus(mean, Eigen::Vector2d(mean(0), expected(1)))(1), 0.0, 1e-9);
  }
}

TEST(ManifoldBlobState, ManifoldsUseTheOrientationPeriod) {
  EXPECT_EQ(blob_state_manifold(true).angle_index(), kStateTheta);
  EXPECT_DOUBLE_EQ(blob_state_manifold(true).period(), kPi);
  EXPECT_DOUBLE_EQ(blob_state_manifold(false).period(), kTwoPi);
  EXPECT_EQ(blob_measurement_manifold(false).angle_index(), kMeasTheta);
}

}  // namespace
}  // namespace evlink::estimator
