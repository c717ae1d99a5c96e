// Motion kinematics: disk speed, linear velocity, random trajectories' bounds and determinism.
#include "evlink/sim/motion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "evlink/core/error.hpp"

namespace evlink::sim {
namespace {

using render::Camera;
using render::Pose;

Eigen::Vector2d image_at(const Motion& m, double t_us) { return render::project(Camera{}, Pose{}, m.position_m(t_us)); }

TEST(Motion, DiskTangentialSpeedAndDiameterAreAsConfigured) {
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 1000; ++trial) {
    CircularMotionConfig c;
    c.centre_px = Eigen::Vector2d(400.0 + 480.0 * u(rng), 200.0 + 320.0 * u(rng));
    c.diameter_px = 50.0 + 700.0 * u(rng);
    c.speed_px_s = 100.0 + 12000.0 * u(rng);
    c.range_m = 0.3 + 20.0 * u(rng);
    c.phase_deg = 360.0 * u(rng);
    c.clockwise = trial % 2 == 0;
    const auto m = make_motion(c, Camera{}, Pose{}, 1e6, 1);
    const double t = 1e6 * u(rng);
    const double h = 1.0;  // µs
    const Eigen::Vector2d v = (image_at(*m, t + h) - image_at(*m, t - h)) / (2.0 * h * 1e-6);
    EXPECT_NEAR(v.norm(), c.speed_px_s, 1e-3 * c.speed_px_s) << "trial " << trial;
    EXPECT_NEAR((image_at(*m, t) - c.centre_px).norm(), 0.5 * c.diameter_px, 1e-6 * c.diameter_px);
    // Direction: clockwise on the image (y down) turns +x into +y.
    const Eigen::Vector2d r = image_at(*m, t) - c.centre_px;
    const double cross = r.x() * v.y() - r.y() * v.x();
    EXPECT_EQ(cross > 0.0, c.clockwise) << "trial " << trial;
  }
}

TEST(Motion, LinearImageVelocityIsExact) {
  LinearMotionConfig c;
  c.start_px = Eigen::Vector2d(100.0, 600.0);
  c.velocity_px_s = Eigen::Vector2d(4100.0, -1234.5);
  c.range_m = 8.0;
  const auto m = make_motion(c, Camera{}, Pose{}, 1e6, 1);
  for (const double t : {0.0, 0.1e6, 0.25e6}) {
    const Eigen::Vector2d p = image_at(*m, t);
    EXPECT_NEAR(p.x(), 100.0 + 4100.0 * t * 1e-6, 1e-7);
    EXPECT_NEAR(p.y(), 600.0 - 1234.5 * t * 1e-6, 1e-7);
  }
  // The drone example of the paper: 20 m/s at 8 m ≈ 4100 px/s.
  LinearMotionConfig w;
  w.start_m = Eigen::Vector3d(-1.0, 0.0, 8.0);
  w.velocity_m_s = Eigen::Vector3d(20.0, 0.0, 0.0);
  const auto mw = make_motion(w, Camera{}, Pose{}, 1e6, 1);
  EXPECT_NEAR((image_at(*mw, 50'001.0) - image_at(*mw, 49'999.0)).norm() / 2e-6, 4115.2, 0.5);
}

TEST(Motion, DroneRespectsSpeedAndAccelerationBoundsAndIsSeeded) {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    DroneMotionConfig c;
    c.max_speed_m_s = 20.0;
    c.max_accel_m_s2 = 15.0;
    c.turn_time_s = 0.3;
    const auto m = make_motion(c, Camera{}, Pose{}, 2e6, seed);
    const auto& traj = dynamic_cast<const PiecewiseAccelTrajectory&>(*m);
    double vmax = 0.0;
    const Eigen::Vector3d centre = render::backproject(Camera{}, Pose{}, c.centre_px, c.range_m);
    // On the 0.5 ms knots: a is constant per step and |v| is largest at a step's ends.
    for (double t = 0.0; t <= 2e6; t += traj.step_us()) {
      const double v = m->velocity_m_s(t).norm();
      vmax = std::max(vmax, v);
      ASSERT_LE(v, c.max_speed_m_s * (1.0 + 1e-9));
      ASSERT_LE(traj.acceleration_m_s2(t).norm(), c.max_accel_m_s2 * (1.0 + 1e-9));
      // Stays roughly in the flight box around the centre (soft spring).
      ASSERT_LT((m->position_m(t) - centre).cwiseAbs().cwiseQuotient(c.extent_m).maxCoeff(), 6.0);
    }
    EXPECT_GT(vmax, 0.2 * c.max_speed_m_s) << "seed " << seed;  // it actually flies
    // Same seed → same trajectory; different seed → different.
    const auto again = make_motion(c, Camera{}, Pose{}, 2e6, seed);
    const auto other = make_motion(c, Camera{}, Pose{}, 2e6, seed + 100);
    EXPECT_EQ(m->position_m(1.234e6), again->position_m(1.234e6));
    EXPECT_NE(m->position_m(1.234e6), other->position_m(1.234e6));
  }
}

TEST(Motion, RandomTrajectoriesAreContinuousWithContinuousVelocity) {
  HandheldMotionConfig h;
  const auto m = make_motion(h, Camera{}, Pose{}, 1e6, 3);
  for (double t = 500.0; t < 1e6; t += 500.0) {  // across every knot
    const Eigen::Vector3d left = m->position_m(t - 1e-3);
    const Eigen::Vector3d right = m->position_m(t + 1e-3);
    ASSERT_LT((left - right).norm(), 1e-6);
    ASSERT_LT((m->velocity_m_s(t - 1e-3) - m->velocity_m_s(t + 1e-3)).norm(), 1e-3);
    const Eigen::Vector3d p = m->position_m(t);
    const Eigen::Vector3d v_num = (m->position_m(t + 0.5) - m->position_m(t - 0.5)) / 1e-6;
    ASSERT_LT((v_num - m->velocity_m_s(t)).norm(), 1e-4 * (1.0 + v_num.norm()) + 1e-5) << p.transpose();
  }
}

TEST(Motion, HandheldRespectsImageBoundsAndJerks) {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    HandheldMotionConfig h;
    h.max_speed_px_s = 3000.0;
    h.max_accel_px_s2 = 60000.0;
    const auto m = make_motion(h, Camera{}, Pose{}, 2e6, seed);  // 2 s: P(no jerk) = e^-12
    const auto& traj = dynamic_cast<const PiecewiseAccelTrajectory&>(*m);
    const double px_per_m = render::focal_px(Camera{}) / h.range_m;
    int changes = 0;
    Eigen::Vector3d prev_a = traj.acceleration_m_s2(0.0);
    for (double t = 0.0; t < 2e6; t += 500.0) {
      ASSERT_LE(m->velocity_m_s(t).norm() * px_per_m, h.max_speed_px_s * (1.0 + 1e-9));
      const Eigen::Vector3d a = traj.acceleration_m_s2(t);
      ASSERT_LE(a.norm() * px_per_m, h.max_accel_px_s2 * (1.0 + 1e-9));
      // Smooth spring dynamics change a by < 2 % of a_max per 0.5 ms step; a jerk by much more.
      if ((a - prev_a).norm() * px_per_m > 0.05 * h.max_accel_px_s2) ++changes;
      prev_a = a;
      ASSERT_LT((image_at(*m, t) - h.centre_px).norm(), 8.0 * h.amplitude_px);
    }
    EXPECT_GT(changes, 0) << "seed " << seed;  // jerky: sudden acceleration changes
  }
}

TEST(Motion, InvalidConfigIsAConfigError) {
  CircularMotionConfig c;
  c.diameter_px = -1.0;
  EXPECT_THROW((void)make_motion(c, Camera{}, Pose{}, 1e6, 1), ConfigError);
  DroneMotionConfig d;
  d.extent_m.z() = 50.0;
  EXPECT_THROW((void)make_motion(d, Camera{}, Pose{}, 1e6, 1), ConfigError);
}

}  // namespace
}  // namespace evlink::sim
