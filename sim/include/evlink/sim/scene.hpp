// The world the emulator looks at, evaluated at any instant t (µs as double: sub-µs allowed).
//
// Camera pose with constant-rate ego-motion (ω body rates, v world velocity):
//   R_wc(t) = R_wc(0) · Exp([ω t]×),   c_w(t) = c_w(0) + v t,   R_wc(0) = Exp(rotation_deg).
// Transmitter j: world position p_j(t) (motion.hpp), image position u_j(t) = π(R_wc(t), c_w(t), p_j(t)),
// modulation m_j(t) (transmitter.hpp), footprint F_j (render/footprint.hpp) at full intensity.
// Distractor d: I_d(t) = I_peak m_d(t),  m_d(t) = 1 − depth sin²(π f t + φ)  (1 when steady).
// Background sensor illuminance of the backdrop: ρ (illuminance + daylight) T / (4 N²).
//
// What the emulator needs, in memory:
//   scene.transmitter(j).position_px(t), .modulation(t), .bit_edges(), .breakpoints(),
//   .footprint(t) (ellipse, peak lux, PSF σ, defocus), .add_stencil(t, rect, out) (closed-form,
//   pixel-integrated F_j at any sub-pixel position), scene.instant(t) for a renderer's
//   render_background / render_footprint / render_tile, scene.background_static(), and per
//   distractor .distractor(d) (at peak), .distractor_flickers(d), .distractor_modulation(d, t).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <span>
#include <vector>

#include "evlink/render/footprint.hpp"
#include "evlink/render/renderer.hpp"
#include "evlink/render/scene_instant.hpp"
#include "evlink/sim/motion.hpp"
#include "evlink/sim/scenario.hpp"
#include "evlink/sim/transmitter.hpp"

namespace evlink::sim {

/// The camera's pose over time.
class CameraTrajectory {
 public:
  explicit CameraTrajectory(const CameraConfig& config);
  [[nodiscard]] render::Pose pose(double t_us) const;
  [[nodiscard]] bool moving() const noexcept { return moving_; }

 private:
  Eigen::Matrix3d r0_;
  Eigen::Vector3d c0_;
  Eigen::Vector3d omega_rad_s_;
  Eigen::Vector3d v_m_s_;
  bool moving_ = false;
};

/// One transmitter in the scene: geometry, emitter and modulation.
class TransmitterModel {
 public:
  TransmitterModel(const TransmitterConfig& config, std::shared_ptr<const CameraTrajectory> camera_path,
                   const render::Camera& camera, double duration_us, std::uint64_t seed);

  [[nodiscard]] const TransmitterConfig& config() const noexcept { return config_; }
  [[nodiscard]] const Transmitter& schedule() const noexcept { return schedule_; }
  [[nodiscard]] const Motion& motion() const noexcept { return *motion_; }

  /// LED centre in the world (m).
  [[nodiscard]] Eigen::Vector3d position_m(double t_us) const { return motion_->position_m(t_us); }
  /// Image-plane centre (px): projection of the LED centre through the camera at t.
  [[nodiscard]] Eigen::Vector2d position_px(double t_us) const;
  /// Image-plane velocity (px/s), central difference over ±0.5 µs.
  [[nodiscard]] Eigen::Vector2d velocity_px_s(double t_us) const;
  /// m(t) ∈ [0, 1]: the LED's commanded output (its driver's level and ramps).
  [[nodiscard]] double modulation(double t_us) const noexcept { return schedule_.modulation(t_us); }
  /// exp(σ n(t)): the fluctuation of its light at the camera (1 when scintillation_sigma = 0).
  [[nodiscard]] double fluctuation(double t_us) const noexcept;
  /// m(t) · fluctuation(t): the factor on the full-intensity footprint the camera receives.
  [[nodiscard]] double light(double t_us) const noexcept { return modulation(t_us) * fluctuation(t_us); }
  /// Every bit boundary (µs).
  [[nodiscard]] std::span<const double> bit_edges() const noexcept { return schedule_.bit_edges(); }
  /// Instants where light(t) has a kink (µs): m's transitions and ramp ends, and the
  /// fluctuation's knots.
  [[nodiscard]] std::span<const double> breakpoints() const noexcept {
    return knot_values_.empty() ? schedule_.breakpoints() : std::span<const double>(breaks_);
  }
  /// The emitter at t, at full intensity.
  [[nodiscard]] render::Emitter emitter(double t_us) const;
  /// Footprint at t at full intensity: centre, ellipse, flux, peak, PSF σ, defocus radius.
  [[nodiscard]] render::FootprintShape footprint(double t_us) const;
  /// Adds scale × the closed-form pixel-integrated footprint at t (lux) over rect to out.
  void add_stencil(double t_us, render::PixelRect rect, std::span<float> out, double scale = 1.0) const;

 private:
  TransmitterConfig config_;
  std::shared_ptr<const CameraTrajectory> camera_path_;
  render::Camera camera_;
  Transmitter schedule_;
  std::unique_ptr<Motion> motion_;
  double knot_us_ = 0.0;               // fluctuation knot spacing (µs)
  std::vector<double> knot_values_;    // σ n_k at t = k · knot_us_ (empty: steady)
  std::vector<double> breaks_;         // schedule breakpoints ∪ knots (when fluctuating)
};

class Scene {
 public:
  /// Validates the scenario (ConfigError) and builds every model; loads the texture (IoError).
  explicit Scene(const Scenario& scenario);

  [[nodiscard]] const Scenario& scenario() const noexcept { return scenario_; }
  [[nodiscard]] const render::Camera& camera() const noexcept { return scenario_.camera.intrinsics; }
  [[nodiscard]] render::Pose camera_pose(double t_us) const { return camera_path_->pose(t_us); }
  [[nodiscard]] std::size_t transmitter_count() const noexcept { return transmitters_.size(); }
  [[nodiscard]] const TransmitterModel& transmitter(std::size_t j) const { return transmitters_.at(j); }
  /// Everything a renderer needs at t.
  [[nodiscard]] render::SceneInstant instant(double t_us) const;
  /// True when B(pixel, t) does not change: no ego-motion and no flickering distractor.
  [[nodiscard]] bool background_static() const noexcept;
  /// True when the camera moves (ego-motion): every background pixel then changes.
  [[nodiscard]] bool camera_moving() const noexcept { return camera_path_->moving(); }
  /// Background lights, in scenario order.
  [[nodiscard]] std::size_t distractor_count() const noexcept { return distractors_.size(); }
  /// Distractor d at peak intensity, placed with the camera pose at t = 0.
  [[nodiscard]] const render::Emitter& distractor(std::size_t d) const { return distractors_.at(d); }
  /// True when distractor d's intensity changes (flicker_hz > 0 and flicker_depth > 0).
  [[nodiscard]] bool distractor_flickers(std::size_t d) const;
  /// m_d(t) = I_d(t) / I_peak ∈ [1 − depth, 1] (1 for a steady light).
  [[nodiscard]] double distractor_modulation(std::size_t d, double t_us) const;
  /// Backdrop sensor illuminance (lux), the uniform part of B.
  [[nodiscard]] double backdrop_lux() const noexcept;
  /// The renderer the scenario asks for (auto: analytic unless a texture is used).
  [[nodiscard]] std::unique_ptr<render::Renderer> make_renderer() const;

 private:
  Scenario scenario_;
  std::shared_ptr<const CameraTrajectory> camera_path_;
  std::vector<TransmitterModel> transmitters_;
  std::shared_ptr<const render::Texture> texture_;
  std::vector<render::Emitter> distractors_;   // at peak intensity
};

/// Makes a renderer by kind (auto → analytic unless the scenario has a texture).
[[nodiscard]] std::unique_ptr<render::Renderer> make_renderer(RendererKind kind, const Scenario& scenario);

}  // namespace evlink::sim
