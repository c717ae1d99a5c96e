// Motion models; equations in motion.hpp.
#include "evlink/sim/motion.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "evlink/core/error.hpp"

namespace evlink::sim {
namespace {

constexpr double kRandomStepUs = 500.0;

class StaticMotion final : public Motion {
 public:
  explicit StaticMotion(const Eigen::Vector3d& p) : p_(p) {}
  [[nodiscard]] Eigen::Vector3d position_m(double) const override { return p_; }
  [[nodiscard]] Eigen::Vector3d velocity_m_s(double) const override { return Eigen::Vector3d::Zero(); }

 private:
  Eigen::Vector3d p_;
};

class LinearMotion final : public Motion {
 public:
  LinearMotion(const Eigen::Vector3d& p0, const Eigen::Vector3d& v) : p0_(p0), v_(v) {}
  [[nodiscard]] Eigen::Vector3d position_m(double t_us) const override { return p0_ + v_ * (t_us * 1e-6); }
  [[nodiscard]] Eigen::Vector3d velocity_m_s(double) const override { return v_; }

 private:
  Eigen::Vector3d p0_;
  Eigen::Vector3d v_;
};

class CircularMotion final : public Motion {
 public:
  CircularMotion(const Eigen::Vector3d& centre, const Eigen::Matrix3d& axes, double radius_m, double omega_rad_s,
                 double phase_rad)
      : c_(centre), axes_(axes), r_(radius_m), w_(omega_rad_s), phi0_(phase_rad) {}
  [[nodiscard]] Eigen::Vector3d position_m(double t_us) const override {
    const double phi = phi0_ + w_ * t_us * 1e-6;
    return c_ + axes_ * Eigen::Vector3d(r_ * std::cos(phi), r_ * std::sin(phi), 0.0);
  }
  [[nodiscard]] Eigen::Vector3d velocity_m_s(double t_us) const override {
    const double phi = phi0_ + w_ * t_us * 1e-6;
    return axes_ * Eigen::Vector3d(-r_ * w_ * std::sin(phi), r_ * w_ * std::cos(phi), 0.0);
  }

 private:
  Eigen::Vector3d c_;
  Eigen::Matrix3d axes_;
  double r_;
  double w_;
  double phi0_;
};

Eigen::Vector3d clip_norm(const Eigen::Vector3d& v, double max) {
  const double n = v.norm();
  return n > max ? Eigen::Vector3d(v * (max / n)) : v;
}

// Integrates desired accelerations with the |a| ≤ a_max, |v| ≤ v_max limits (motion.hpp).
template <typename Desired>
void integrate(std::size_t steps, double dt_s, double a_max, double v_max, Desired&& desired,
               std::vector<Eigen::Vector3d>& p, std::vector<Eigen::Vector3d>& v, std::vector<Eigen::Vector3d>& a) {
  p.assign(1, Eigen::Vector3d::Zero());
  v.assign(1, Eigen::Vector3d::Zero());
  a.clear();
  for (std::size_t k = 0; k < steps; ++k) {
    Eigen::Vector3d ak = clip_norm(desired(k, p.back(), v.back()), a_max);
    const Eigen::Vector3d v_next = clip_norm(v.back() + ak * dt_s, v_max);
    ak = (v_next - v.back()) / dt_s;
    p.push_back(p.back() + v.back() * dt_s + 0.5 * ak * dt_s * dt_s);
    v.push_back(v_next);
    a.push_back(ak);
  }
}

std::unique_ptr<Motion> to_world(const Eigen::Vector3d& centre_w, const Eigen::Matrix3d& r_wc, double scale,
                                 std::vector<Eigen::Vector3d> p, std::vector<Eigen::Vector3d> v,
                                 std::vector<Eigen::Vector3d> a) {
  for (Eigen::Vector3d& x : p) x = centre_w + r_wc * (x * scale);
  for (Eigen::Vector3d& x : v) x = r_wc * (x * scale);
  for (Eigen::Vector3d& x : a) x = r_wc * (x * scale);
  return std::make_unique<PiecewiseAccelTrajectory>(kRandomStepUs, std::move(p), std::move(v), std::move(a));
}

std::uint64_t mix_seed(std::uint64_t seed) {
  // splitmix64 finaliser: decorrelates nearby seeds.
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

}  // namespace

PiecewiseAccelTrajectory::PiecewiseAccelTrajectory(double step_us, std::vector<Eigen::Vector3d> p,
                                                   std::vector<Eigen::Vector3d> v, std::vector<Eigen::Vector3d> a)
    : step_us_(step_us), p_(std::move(p)), v_(std::move(v)), a_(std::move(a)) {
  if (a_.empty() || p_.size() != a_.size() + 1 || v_.size() != p_.size() || !(step_us_ > 0.0)) {
    throw std::invalid_argument("PiecewiseAccelTrajectory: needs n+1 knots, n steps and a step > 0");
  }
}

std::size_t PiecewiseAccelTrajectory::index(double t_us, double& tau_s) const noexcept {
  const double tt = std::clamp(t_us, 0.0, step_us_ * static_cast<double>(a_.size()));
  const auto k = std::min(a_.size() - 1, static_cast<std::size_t>(tt / step_us_));
  tau_s = (tt - static_cast<double>(k) * step_us_) * 1e-6;
  return k;
}

Eigen::Vector3d PiecewiseAccelTrajectory::position_m(double t_us) const {
  double tau = 0.0;
  const std::size_t k = index(t_us, tau);
  return p_[k] + v_[k] * tau + 0.5 * a_[k] * tau * tau;
}

Eigen::Vector3d PiecewiseAccelTrajectory::velocity_m_s(double t_us) const {
  double tau = 0.0;
  const std::size_t k = index(t_us, tau);
  if (t_us > step_us_ * static_cast<double>(a_.size()) || t_us < 0.0) return Eigen::Vector3d::Zero();
  return v_[k] + a_[k] * tau;
}

Eigen::Vector3d PiecewiseAccelTrajectory::acceleration_m_s2(double t_us) const {
  double tau = 0.0;
  return a_[index(t_us, tau)];
}

std::unique_ptr<Motion> make_motion(const MotionConfig& config, const render::Camera& camera,
                                    const render::Pose& pose, double duration_us, std::uint64_t seed) {
  validate(config);
  const double f = render::focal_px(camera);
  const std::size_t steps = static_cast<std::size_t>(std::ceil(std::max(duration_us, 1.0) / kRandomStepUs)) + 1;
  const double dt = kRandomStepUs * 1e-6;
  if (const auto* s = std::get_if<StaticMotionConfig>(&config)) {
    return std::make_unique<StaticMotion>(s->position_m ? *s->position_m
                                                        : render::backproject(camera, pose, s->position_px, s->range_m));
  }
  if (const auto* l = std::get_if<LinearMotionConfig>(&config)) {
    if (l->start_m) return std::make_unique<LinearMotion>(*l->start_m, *l->velocity_m_s);
    const Eigen::Vector3d p0 = render::backproject(camera, pose, l->start_px, l->range_m);
    const Eigen::Vector3d v_c(l->velocity_px_s.x() * l->range_m / f, l->velocity_px_s.y() * l->range_m / f, 0.0);
    return std::make_unique<LinearMotion>(p0, pose.rotation_wc * v_c);
  }
  if (const auto* c = std::get_if<CircularMotionConfig>(&config)) {
    const double rho = 0.5 * c->diameter_px;
    const double omega = (c->clockwise ? 1.0 : -1.0) * c->speed_px_s / rho;
    return std::make_unique<CircularMotion>(render::backproject(camera, pose, c->centre_px, c->range_m),
                                            pose.rotation_wc, rho * c->range_m / f, omega,
                                            c->phase_deg * std::numbers::pi / 180.0);
  }
  if (const auto* d = std::get_if<DroneMotionConfig>(&config)) {
    std::mt19937_64 rng(mix_seed(d->seed != 0 ? d->seed : seed));
    std::normal_distribution<double> n01(0.0, 1.0);
    const double decay = std::exp(-dt / d->turn_time_s);
    const double sigma = d->max_accel_m_s2 / std::sqrt(3.0);
    const double kick = sigma * std::sqrt(1.0 - decay * decay);
    Eigen::Vector3d ou(n01(rng), n01(rng), n01(rng));
    ou *= sigma;
    const Eigen::Vector3d spring = Eigen::Vector3d::Constant(d->max_accel_m_s2).cwiseQuotient(d->extent_m);
    std::vector<Eigen::Vector3d> p;
    std::vector<Eigen::Vector3d> v;
    std::vector<Eigen::Vector3d> a;
    integrate(
        steps, dt, d->max_accel_m_s2, d->max_speed_m_s,
        [&](std::size_t, const Eigen::Vector3d& pk, const Eigen::Vector3d&) {
          ou = ou * decay + kick * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
          return Eigen::Vector3d(ou - spring.cwiseProduct(pk));
        },
        p, v, a);
    return to_world(render::backproject(camera, pose, d->centre_px, d->range_m), pose.rotation_wc, 1.0, std::move(p),
                    std::move(v), std::move(a));
  }
  const auto& h = std::get<HandheldMotionConfig>(config);
  std::mt19937_64 rng(mix_seed(h.seed != 0 ? h.seed : seed));
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double p_jerk = 1.0 - std::exp(-h.jerk_rate_hz * dt);
  const double w0 = std::sqrt(0.5 * h.max_accel_px_s2 / h.amplitude_px);
  const double zeta = 0.5;
  Eigen::Vector3d jerk = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> p;
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3d> a;
  integrate(
      steps, dt, h.max_accel_px_s2, h.max_speed_px_s,
      [&](std::size_t k, const Eigen::Vector3d& pk, const Eigen::Vector3d& vk) {
        if (k == 0 || u01(rng) < p_jerk) {
          const double ang = 2.0 * std::numbers::pi * u01(rng);
          const double mag = h.max_accel_px_s2 * (0.3 + 0.7 * u01(rng));
          jerk = Eigen::Vector3d(mag * std::cos(ang), mag * std::sin(ang), 0.0);
        }
        return Eigen::Vector3d(jerk - w0 * w0 * pk - 2.0 * zeta * w0 * vk);
      },
      p, v, a);
  return to_world(render::backproject(camera, pose, h.centre_px, h.range_m), pose.rotation_wc, h.range_m / f,
                  std::move(p), std::move(v), std::move(a));
}

}  // namespace evlink::sim
