// Transmitter motion: the LED centre in the world (m) as a function of time (µs, sub-µs allowed).
//
// Image-plane specifications (px, px/s at depth range_m) are mapped to the world through the
// initial camera pose (t = 0): p_w = c_w + R_wc z [(u − c_x)/f_px, (v − c_y)/f_px, 1]. A plane at
// constant depth z images with uniform scale f_px / z, so while the camera is still, image speeds
// equal the configured px/s exactly.
//   static:    p(t) = p0
//   linear:    p(t) = p0 + v t
//   circular:  p(t) = C + R_wc r (cos φ(t), sin φ(t), 0),  φ(t) = φ0 ± (s/ρ) t,
//              r = ρ z / f_px, ρ = diameter_px / 2, s = speed_px_s (tangential image speed s).
//   drone / handheld: a seeded random trajectory integrated exactly on a 0.5 ms grid with
//              piecewise-constant acceleration a_k:
//                p(t_k + τ) = p_k + v_k τ + ½ a_k τ²,   v_{k+1} = v_k + a_k Δt.
//              a_k is the desired acceleration clipped to |a| ≤ a_max, and then reduced so that
//              v_{k+1} lies in the ball |v| ≤ v_max (projection onto a convex set is
//              non-expansive, so |a_k| stays ≤ a_max; speed on a step is a convex combination of
//              its endpoints, so |v(t)| ≤ v_max everywhere).
//              drone (3-D, m): desired a = OU process (time constant turn_time, std a_max/√3 per
//                axis) − (a_max / extent) ⊙ (p − c)  (spring to the centre).
//              handheld (image plane at range_m, px): desired a = jump process (a new random
//                acceleration, uniform direction, magnitude U(0.3, 1) a_max, at Poisson instants of
//                rate jerk_rate) − ω0² (p − c) − 2 ζ ω0 v, ω0 = sqrt(0.5 a_max / amplitude),
//                ζ = 0.5 (the hand pulls back towards where it is held).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "evlink/render/camera.hpp"
#include "evlink/sim/scenario.hpp"

namespace evlink::sim {

class Motion {
 public:
  virtual ~Motion() = default;
  /// LED centre in the world at t (m).
  [[nodiscard]] virtual Eigen::Vector3d position_m(double t_us) const = 0;
  /// World velocity at t (m/s).
  [[nodiscard]] virtual Eigen::Vector3d velocity_m_s(double t_us) const = 0;
};

/// Builds the motion of a transmitter; validates the config (ConfigError). The random kinds use
/// config.seed, or `seed` when that is 0; they are generated over [0, duration_us].
[[nodiscard]] std::unique_ptr<Motion> make_motion(const MotionConfig& config, const render::Camera& camera,
                                                  const render::Pose& initial_pose, double duration_us,
                                                  std::uint64_t seed);

/// A trajectory with piecewise-constant acceleration on a uniform grid (the random kinds).
class PiecewiseAccelTrajectory final : public Motion {
 public:
  PiecewiseAccelTrajectory(double step_us, std::vector<Eigen::Vector3d> p, std::vector<Eigen::Vector3d> v,
                           std::vector<Eigen::Vector3d> a);
  [[nodiscard]] Eigen::Vector3d position_m(double t_us) const override;
  [[nodiscard]] Eigen::Vector3d velocity_m_s(double t_us) const override;
  /// Acceleration on the step containing t (m/s²).
  [[nodiscard]] Eigen::Vector3d acceleration_m_s2(double t_us) const;
  [[nodiscard]] double step_us() const noexcept { return step_us_; }
  [[nodiscard]] std::size_t steps() const noexcept { return a_.size(); }

 private:
  [[nodiscard]] std::size_t index(double t_us, double& tau_s) const noexcept;
  double step_us_;
  std::vector<Eigen::Vector3d> p_;
  std::vector<Eigen::Vector3d> v_;
  std::vector<Eigen::Vector3d> a_;
};

}  // namespace evlink::sim
