// Adapter: a sim::Scene as the emulator's irradiance source (emulator/irradiance_source.hpp).
//
//   I_k(t) = B_k + Σ_{j < J} m_j(t) F_j(x_k − c_j(t)) + Σ_{d flickering} depth_d cos²(θ_d(t)) F_d(x_k − c_d)
//   B_k    = backdrop + Σ_{d steady} F_d + Σ_{d flickering} (1 − depth_d) F_d,   θ_d = π f_d t + φ_d,
// which is the scene's lamp I_d(t) = I_peak (1 − depth sin² θ) = I_peak (1 − depth + depth cos² θ)
// split into its constant part (static background) and a modulated source with m = cos² θ ∈ [0, 1]
// and footprint depth_d·F_d (F_d at peak intensity).
//
// Source indices: i < J = scene.transmitter_count() are the scene's transmitters (same index as
// sim::Scene::transmitter(i)); indices J ≤ i < transmitter_count() are the flickering distractors,
// in scenario order. They are sources only for the emulator: ground truth, receivers and scoring
// use sim::Scene, never these extra indices.
//
//   background(out)       B of the whole array at t = 0, rendered by the scenario's renderer with
//                         the steady distractors and the constant part of the flickering ones.
//                         With camera ego-motion and a textured plane, B moves on every pixel:
//                         background_dynamic() is true and background_at(t) gives it (below), for
//                         the KeyframeEmulator (emulator/emulator.hpp: make_emulator). A uniform
//                         backdrop alone does not change when the camera moves (it lies at
//                         infinity), so such a scene stays static and sparse.
//   background_at(t, out) B under the camera pose at t, by warping one reference image: the
//                         background rendered at t = 0 over the array grown by a margin that
//                         covers the run's image motion (background_speed_px_s() × duration,
//                         ≤ 1024 px). Each pixel's ray at t is intersected with the textured plane
//                         (inside its extent) and the hit point projected into the t = 0 camera,
//                         or, when it misses the plane, its direction is (the backdrop at
//                         infinity), and the reference is read there bilinearly (clamped at its
//                         border). The warp is exact for the geometry of a plane and a backdrop
//                         at infinity; it keeps the t = 0 defocus blur and vignetting of each
//                         surface point (they change by < 1 % over a few cm of travel or a few
//                         degrees of turn). Distractor lights with ego-motion are refused (their
//                         parallax is not modelled). Config::allow_dynamic_background freezes B
//                         at t = 0 instead (tests).
//   transmitter(i, t, s)  i < J: centre = TransmitterModel::position_px(t), m = modulation(t) (the
//                         value just before t for Side::kBefore), footprint = the pixel-integrated
//                         closed-form stencil F_i (render/footprint.hpp) computed on a pixel grid
//                         aligned with the centre quantised to phase_step_px; the emulator's
//                         bilinear read-out then shifts it by the residual (≤ phase_step_px / 2),
//                         which adds at most δ(1 − δ) ≈ δ px² of variance. Stencils are cached per
//                         phase and recomputed when the footprint's flux, axes or blur change by
//                         more than shape_tolerance; a sample's stencil stays valid until two
//                         further recomputations of that transmitter.
//                         i ≥ J: a distractor at its fixed image position (camera pose at t = 0),
//                         its closed-form pixel-integrated stencil at peak intensity rendered once
//                         on the pixel grid (no residual shift), scale depth_d, m = cos² θ_d(t)
//                         (smooth: both sides equal). Static, so it drives only its stencil's
//                         pixels, in every step of the run.
//   breakpoints(t0, t1)   every transmitter's modulation breakpoints (ramp starts and ends), and
//                         for each flickering distractor N_d uniformly spaced sample instants per
//                         period at phases π f t + φ = kπ/N_d (N_d even, so every peak and trough
//                         is one). m_d is smooth there, but the emulator takes the irradiance as
//                         linear between grid nodes; the linear interpolant of the lamp's
//                         I/I_peak = 1 − depth/2 + (depth/2) cos 2θ between nodes h = 1/(N f) apart
//                         errs by at most (h²/8)·max|d²(I/I_peak)/dt²| = depth·π²/(4N²) (other grid
//                         nodes only shorten the chords), so N_d is the smallest even N with that
//                         ≤ flicker_tolerance (64 for depth 0.8 at 5e-4). In log units the error is
//                         ≤ flicker_tolerance / (1 − depth) where the lamp dominates B (2.5e-3 for
//                         depth 0.8, 1/80 of a 0.2 threshold).
//
// The emulator starts every pixel at B: a flickering lamp is then seen to step from its minimum
// to its t = 0 level in the first step (as an LED that is on at t = 0 is), a start-up transient
// of ln(I_d(0) / ((1 − depth) I_peak)) at most on the lamp's core, settled within a period.
#pragma once

#include <cstddef>
#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <utility>
#include <vector>

#include "evlink/render/footprint.hpp"
#include "evlink/sim/emulator/irradiance_source.hpp"
#include "evlink/sim/scene.hpp"

namespace evlink::sim {

class SceneSource final : public emulator::IrradianceSource {
 public:
  struct Config {
    double phase_step_px = 1.0 / 32.0;     ///< sub-pixel quantisation of stencil centres (px), (0, 0.5]
    double shape_tolerance = 2e-3;         ///< relative change that triggers a new stencil set
    bool allow_dynamic_background = false; ///< freeze B at t = 0 even when the camera moves (tests)
    /// Largest |m_lin(t) − m_d(t)| of a flickering distractor's modulation between its sample
    /// instants (fraction of the peak intensity), [1e-6, 0.1].
    double flicker_tolerance = 5e-4;
  };

  /// The scene must outlive the source. Throws ConfigError on a bad config, and on camera
  /// ego-motion with distractor lights.
  SceneSource(const Scene& scene, const Config& config);
  explicit SceneSource(const Scene& scene);

  [[nodiscard]] Geometry geometry() const override;
  void background(std::span<float> out) const override;
  /// Scene transmitters plus flickering distractors (indices ≥ scene.transmitter_count()).
  [[nodiscard]] std::size_t transmitter_count() const override {
    return scene_.transmitter_count() + flickers_.size();
  }
  /// Number of flickering distractors presented as sources.
  [[nodiscard]] std::size_t flicker_count() const noexcept { return flickers_.size(); }
  /// Scenario index of the distractor behind source i (i ≥ scene.transmitter_count()).
  [[nodiscard]] std::size_t distractor_of(std::size_t i) const { return flickers_.at(i - scene_.transmitter_count()).distractor; }
  /// Sample instants per flicker period of source i (i ≥ scene.transmitter_count()).
  [[nodiscard]] int samples_per_period(std::size_t i) const { return flickers_.at(i - scene_.transmitter_count()).samples_per_period; }
  [[nodiscard]] emulator::TransmitterSample transmitter(std::size_t i, double t_us,
                                                        emulator::Side side) const override;
  void breakpoints(double t0_us, double t1_us, std::vector<double>& out) const override;
  [[nodiscard]] bool background_dynamic() const override { return !reference_.empty(); }
  void background_at(double t_us, std::span<float> out) const override;
  [[nodiscard]] double background_speed_px_s() const override { return background_speed_px_s_; }

 private:
  struct Stencil {
    std::vector<float> values;
    std::uint16_t width = 0;
    std::uint16_t height = 0;
    double origin_x = 0.0;   // grid column of the quantised centre
    double origin_y = 0.0;
  };
  struct Cache {
    render::FootprintShape shape;                       // shape the stencils were made for
    std::map<std::pair<int, int>, std::unique_ptr<Stencil>> by_phase;
    std::vector<std::map<std::pair<int, int>, std::unique_ptr<Stencil>>> retired;
  };
  /// A flickering distractor as a static-position source.
  struct Flicker {
    std::size_t distractor = 0;   // scenario index
    bool visible = false;
    double x_px = 0.0, y_px = 0.0;
    Stencil stencil;              // at peak intensity, grid aligned with the pixel centres
    double depth = 0.0;           // stencil scale
    double omega_rad_us = 0.0;    // π f (rad/µs): θ = omega·t + phase
    double phase_rad = 0.0;
    int samples_per_period = 0;   // N_d (even)
    double step_us = 0.0;         // 1 / (N_d f)
    double offset_us = 0.0;       // sample k at k·step_us − offset_us (phase φ / (π f))
  };
  [[nodiscard]] const Stencil& stencil_for(std::size_t i, const render::FootprintShape& shape, int qx, int qy) const;

  /// Renders the moving background's reference image and sets its speed bound.
  void init_moving_background();
  /// B over `rect` at t = 0 (the static background, or the moving one's reference).
  void render_background_rect(render::PixelRect rect, std::span<float> out) const;

  const Scene& scene_;
  Config config_;
  // Moving background: the reference image (empty when B is static) and its placement.
  std::vector<float> reference_;
  render::PixelRect reference_rect_{};
  double background_speed_px_s_ = 0.0;
  mutable std::mutex mutex_;
  mutable std::vector<Cache> caches_;
  std::vector<Flicker> flickers_;
};

}  // namespace evlink::sim
