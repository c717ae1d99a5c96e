// Manifold vocabulary for the trackers: R^n in which at most one coordinate is an angle (an S^1
// factor of a chosen period), and the weighted mean on it.
//
// With the angle stored as a scalar the ambient and tangent dimensions are equal, and the group is
// abelian (additive with a wrap), so left and right retractions coincide and no Jacobian of a
// chart change is needed (architecture.md §5):
//
//   plus(x, d)  = (x_r + d_r,  wrap(x_θ + d_θ))        retraction
//   minus(y, x) = (y_r − x_r,  wrap(y_θ − x_θ))        y ⊖ x, angle part in [−period/2, period/2)
//
// For every x, y and every |d_θ| < period/2 these satisfy the retraction axioms
//   plus(x, 0) = x,  plus(x, minus(y, x)) = y,  minus(plus(x, d), x) = d,  |minus(y, x)_θ| <= period/2,
// which tests/estimator/estimator/manifold_test.cpp checks over random trials.
//
// The weighted mean is the fixed point of Σ_i w_i · minus(y_i, μ) = 0, found by the iteration
// μ ← plus(μ, Σ_i w_i · minus(y_i, μ)). Unlike a closed-form circular mean (atan2 of weighted sines
// and cosines) it stays correct when some weights are negative, as the central weight of a scaled
// unscented transform is; it only needs Σ_i w_i = 1.
#pragma once

#include <cmath>
#include <numbers>

#include <Eigen/Core>

namespace evlink::estimator {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;

/// Wraps a (rad) into [−period/2, period/2). period must be > 0.
[[nodiscard]] inline double wrap_period(double a, double period) noexcept {
  const double half = 0.5 * period;
  double r = std::fmod(a + half, period);
  if (r < 0.0) r += period;
  double out = r - half;
  // fmod and the addition can round onto the excluded end point.
  if (out >= half) out -= period;
  if (out < -half) out = -half;
  return out;
}

/// Wraps an angle (rad) into [−π, π).
[[nodiscard]] inline double wrap_angle(double a) noexcept { return wrap_period(a, kTwoPi); }

/// Wraps an axial angle (an orientation of an ellipse or a line, defined modulo π) into
/// [−π/2, π/2).
[[nodiscard]] inline double wrap_axial(double a) noexcept { return wrap_period(a, kPi); }

/// R^N with at most one circular coordinate: R^(N−1) × S^1 (the circle of the given period at
/// angle_index), or plain R^N when constructed without an angle. Points and tangent vectors are
/// both N-vectors (the angle is stored as a scalar).
template <int N>
class RnS1Manifold {
 public:
  static constexpr int kDim = N;
  using Point = Eigen::Matrix<double, N, 1>;
  using Tangent = Eigen::Matrix<double, N, 1>;

  /// Plain R^N: plus and minus are vector addition and subtraction (nothing is wrapped).
  constexpr RnS1Manifold() noexcept = default;

  /// R^(N−1) × S^1 with the angle at angle_index in [0, N) and the given period (rad, > 0; 2π for
  /// a direction, π for an axial orientation).
  constexpr RnS1Manifold(int angle_index, double period) noexcept
      : angle_index_(angle_index), period_(period) {}

  [[nodiscard]] constexpr bool has_angle() const noexcept { return angle_index_ >= 0; }
  [[nodiscard]] constexpr int angle_index() const noexcept { return angle_index_; }
  [[nodiscard]] constexpr double period() const noexcept { return period_; }

  /// Retraction x ⊕ delta.
  [[nodiscard]] Point plus(const Point& x, const Tangent& delta) const noexcept {
    Point out = x + delta;
    if (has_angle()) out(angle_index_) = wrap_period(out(angle_index_), period_);
    return out;
  }

  /// y ⊖ x, the tangent vector at x that plus() maps onto y; its angle part is the shortest
  /// difference, in [−period/2, period/2).
  [[nodiscard]] Tangent minus(const Point& y, const Point& x) const noexcept {
    Tangent out = y - x;
    if (has_angle()) out(angle_index_) = wrap_period(out(angle_index_), period_);
    return out;
  }

  /// The canonical representative of x (angle wrapped into [−period/2, period/2)).
  [[nodiscard]] Point normalised(const Point& x) const noexcept { return plus(x, Tangent::Zero()); }

 private:
  int angle_index_ = -1;
  double period_ = kTwoPi;
};

/// Weighted mean of the columns of points on manifold m (weights sum to 1; some may be
/// negative), by the fixed-point iteration in the file comment started at initial. Stops when the
/// step's norm falls below tolerance or after max_iterations steps. On R^N the first step already
/// gives Σ w_i y_i exactly.
template <class Manifold, int Count>
[[nodiscard]] typename Manifold::Point weighted_mean(
    const Manifold& m, const Eigen::Matrix<double, Manifold::kDim, Count>& points,
    const Eigen::Matrix<double, Count, 1>& weights, const typename Manifold::Point& initial,
    int max_iterations = 20, double tolerance = 1e-12) noexcept {
  using Tangent = typename Manifold::Tangent;
  typename Manifold::Point mu = initial;
  for (int it = 0; it < max_iterations; ++it) {
    Tangent step = Tangent::Zero();
    for (int i = 0; i < Count; ++i) {
      const typename Manifold::Point yi = points.col(i);
      step += weights(i) * m.minus(yi, mu);
    }
    mu = m.plus(mu, step);
    if (step.norm() < tolerance) break;
  }
  return mu;
}

}  // namespace evlink::estimator
