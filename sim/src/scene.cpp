// Scene evaluation; equations in scene.hpp.
#include "evlink/sim/scene.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "evlink/core/error.hpp"
#include "evlink/render/analytic_renderer.hpp"
#include "evlink/render/image_io.hpp"
#include "evlink/render/osmesa_renderer.hpp"

namespace evlink::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

Transmitter::Config schedule_config(const TransmitterConfig& t, double duration_us) {
  Transmitter::Config c;
  c.bit_rate_hz = t.bit_rate_hz;
  c.rise_time_us = t.rise_time_us;
  c.fall_time_us = t.fall_time_us;
  c.framing = t.framing;
  c.message = t.message;
  c.repeats = t.repeats;
  c.idle_level = t.idle_level;
  const double period = 1e6 / t.bit_rate_hz;
  c.lead_in_us = t.lead_in_us.value_or(20.0 * period);
  c.idle_gap_us = t.idle_gap_us.value_or(20.0 * period);
  c.end_us = duration_us;
  return c;
}

}  // namespace

CameraTrajectory::CameraTrajectory(const CameraConfig& c)
    : r0_(exp_so3(c.rotation_deg * kDeg)),
      c0_(c.position_m),
      omega_rad_s_(c.rotation_rate_deg_s * kDeg),
      v_m_s_(c.velocity_m_s),
      moving_(c.rotation_rate_deg_s.squaredNorm() > 0.0 || c.velocity_m_s.squaredNorm() > 0.0) {}

render::Pose CameraTrajectory::pose(double t_us) const {
  render::Pose p;
  const double t = t_us * 1e-6;
  p.rotation_wc = r0_ * exp_so3(omega_rad_s_ * t);
  p.position_w = c0_ + v_m_s_ * t;
  return p;
}

TransmitterModel::TransmitterModel(const TransmitterConfig& config, std::shared_ptr<const CameraTrajectory> camera_path,
                                   const render::Camera& camera, double duration_us, std::uint64_t seed)
    : config_(config),
      camera_path_(std::move(camera_path)),
      camera_(camera),
      schedule_(schedule_config(config, duration_us)),
      motion_(make_motion(config.motion, camera, camera_path_->pose(0.0), duration_us, seed)) {
  validate(config.led);
  if (config.scintillation_sigma > 0.0) {
    // Knots every 1/scintillation_hz from t = 0 to past the end, seeded apart from the motion.
    knot_us_ = 1e6 / config.scintillation_hz;
    const auto n = static_cast<std::size_t>(std::ceil(duration_us / knot_us_)) + 2;
    std::mt19937_64 rng(seed ^ 0x5c1e7111a7e5ULL);
    std::normal_distribution<double> normal(0.0, 1.0);
    knot_values_.resize(n);
    for (double& v : knot_values_) v = config.scintillation_sigma * normal(rng);
    const std::span<const double> b = schedule_.breakpoints();
    breaks_.reserve(b.size() + n);
    for (std::size_t k = 1; k < n; ++k) breaks_.push_back(static_cast<double>(k) * knot_us_);
    const std::size_t knots_end = breaks_.size();
    breaks_.insert(breaks_.end(), b.begin(), b.end());
    std::inplace_merge(breaks_.begin(), breaks_.begin() + static_cast<std::ptrdiff_t>(knots_end), breaks_.end());
    breaks_.erase(std::unique(breaks_.begin(), breaks_.end()), breaks_.end());
  }
}

double TransmitterModel::fluctuation(double t_us) const noexcept {
  if (knot_values_.empty()) return 1.0;
  const double x = std::max(t_us, 0.0) / knot_us_;
  const auto k = std::min(static_cast<std::size_t>(x), knot_values_.size() - 2);
  const double f = std::min(x - static_cast<double>(k), 1.0);
  return std::exp(knot_values_[k] + (knot_values_[k + 1] - knot_values_[k]) * f);
}

Eigen::Vector2d TransmitterModel::position_px(double t_us) const {
  return render::project(camera_, camera_path_->pose(t_us), motion_->position_m(t_us));
}

Eigen::Vector2d TransmitterModel::velocity_px_s(double t_us) const {
  return (position_px(t_us + 0.5) - position_px(t_us - 0.5)) * 1e6;
}

render::Emitter TransmitterModel::emitter(double t_us) const {
  render::Emitter e;
  e.position_w = motion_->position_m(t_us);
  e.intensity_cd = config_.led.intensity_cd;
  e.diameter_m = config_.led.emitter_diameter_mm * 1e-3;
  e.tilt_rad = config_.led.tilt_deg * kDeg;
  e.tilt_axis_rad = config_.led.tilt_axis_deg * kDeg;
  e.profile = config_.led.profile;
  return e;
}

render::FootprintShape TransmitterModel::footprint(double t_us) const {
  return render::footprint_shape(camera_, camera_path_->pose(t_us), emitter(t_us));
}

void TransmitterModel::add_stencil(double t_us, render::PixelRect rect, std::span<float> out, double scale) const {
  render::add_footprint(footprint(t_us), rect, out, scale);
}

Scene::Scene(const Scenario& scenario) : scenario_(scenario) {
  validate(scenario_);
  camera_path_ = std::make_shared<const CameraTrajectory>(scenario_.camera);
  const auto duration = static_cast<double>(scenario_.duration_us);
  transmitters_.reserve(scenario_.transmitters.size());
  for (std::size_t j = 0; j < scenario_.transmitters.size(); ++j) {
    transmitters_.emplace_back(scenario_.transmitters[j], camera_path_, camera(), duration,
                               scenario_.seed * 1000003ULL + j + 1);
  }
  const render::Pose p0 = camera_path_->pose(0.0);
  for (const DistractorConfig& d : scenario_.background.distractors) {
    render::Emitter e;
    e.position_w = render::backproject(camera(), p0, d.position_px, d.range_m);
    e.intensity_cd = d.intensity_cd;
    e.diameter_m = d.diameter_mm * 1e-3;
    distractors_.push_back(e);
  }
  if (scenario_.background.texture) texture_ = render::load_texture(scenario_.background.texture->file);
}

bool Scene::background_static() const noexcept {
  if (camera_path_->moving()) return false;
  for (std::size_t d = 0; d < distractors_.size(); ++d) {
    if (distractor_flickers(d)) return false;
  }
  return true;
}

bool Scene::distractor_flickers(std::size_t d) const {
  const DistractorConfig& c = scenario_.background.distractors.at(d);
  return c.flicker_hz > 0.0 && c.flicker_depth > 0.0;
}

double Scene::distractor_modulation(std::size_t d, double t_us) const {
  const DistractorConfig& c = scenario_.background.distractors.at(d);
  if (c.flicker_hz <= 0.0) return 1.0;
  const double sn = std::sin(std::numbers::pi * c.flicker_hz * t_us * 1e-6 + c.phase_deg * kDeg);
  return 1.0 - c.flicker_depth * sn * sn;
}

double Scene::backdrop_lux() const noexcept {
  const BackgroundConfig& b = scenario_.background;
  return render::sensor_lux_lambertian(camera(), b.illuminance_lux + b.daylight_lux, b.reflectance);
}

render::SceneInstant Scene::instant(double t_us) const {
  render::SceneInstant s;
  s.t_us = t_us;
  s.camera = camera();
  s.pose = camera_path_->pose(t_us);
  const BackgroundConfig& b = scenario_.background;
  s.background.scene_lux = b.illuminance_lux + b.daylight_lux;
  s.background.reflectance = b.reflectance;
  if (texture_) {
    const render::Pose p0 = camera_path_->pose(0.0);
    s.background.texture = texture_;
    s.background.plane_centre_w = p0.position_w + p0.rotation_wc * Eigen::Vector3d(0.0, 0.0, b.texture->distance_m);
    s.background.plane_axes_w = p0.rotation_wc;
    s.background.plane_width_m = b.texture->width_m;
    s.background.plane_height_m = b.texture->width_m * texture_->height / texture_->width;
    s.background.texture_gain = b.texture->gain;
  }
  for (const TransmitterModel& t : transmitters_) {
    s.transmitters.push_back(t.emitter(t_us));
    s.modulation.push_back(t.light(t_us));
  }
  for (std::size_t k = 0; k < distractors_.size(); ++k) {
    render::Emitter e = distractors_[k];
    e.intensity_cd *= distractor_modulation(k, t_us);
    s.distractors.push_back(e);
  }
  return s;
}

std::unique_ptr<render::Renderer> make_renderer(RendererKind kind, const Scenario& scenario) {
  if (kind == RendererKind::kAuto) {
    kind = scenario.background.texture ? RendererKind::kOsMesa : RendererKind::kAnalytic;
  }
  if (kind == RendererKind::kAnalytic) {
    if (scenario.background.texture) {
      throw ConfigError("render.renderer", "analytic cannot render a textured background (use osmesa)");
    }
    return std::make_unique<render::AnalyticRenderer>();
  }
  render::OsMesaRenderer::Config c;
  c.supersample = scenario.render.supersample;
  c.max_aperture_samples = scenario.render.max_aperture_samples;
  return std::make_unique<render::OsMesaRenderer>(c);
}

std::unique_ptr<render::Renderer> Scene::make_renderer() const {
  return sim::make_renderer(scenario_.render.renderer, scenario_);
}

}  // namespace evlink::sim
