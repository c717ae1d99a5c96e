// Adapter: a sim::Scene as the emulator's irradiance source (emulator/irradiance_source.hpp).
//
//   background(out)       B of the whole array at t = 0, rendered by the scenario's renderer
//                         (OSMesa for a textured plane, else closed form); the emulator takes B as
//                         static, so scenes with ego-motion or flickering lights are refused
//                         unless Config::allow_dynamic_background (then B is frozen at t = 0).
//   transmitter(i, t, s)  centre = TransmitterModel::position_px(t), m = modulation(t) (the value
//                         just before t for Side::kBefore), footprint = the pixel-integrated
//                         closed-form stencil F_i (render/footprint.hpp) computed on a pixel grid
//                         aligned with the centre quantised to phase_step_px; the emulator's
//                         bilinear read-out then shifts it by the residual (≤ phase_step_px / 2),
//                         which adds at most δ(1 − δ) ≈ δ px² of variance. Stencils are cached per
//                         phase and recomputed when the footprint's flux, axes or blur change by
//                         more than shape_tolerance; a sample's stencil stays valid until two
//                         further recomputations of that transmitter.
//   breakpoints(t0, t1)   every transmitter's modulation breakpoints (ramp starts and ends).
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
    bool allow_dynamic_background = false; ///< accept ego-motion / flicker with B frozen at t = 0
  };

  /// The scene must outlive the source. Throws ConfigError on a bad config or a dynamic
  /// background that is not allowed.
  SceneSource(const Scene& scene, const Config& config);
  explicit SceneSource(const Scene& scene);

  [[nodiscard]] Geometry geometry() const override;
  void background(std::span<float> out) const override;
  [[nodiscard]] std::size_t transmitter_count() const override { return scene_.transmitter_count(); }
  [[nodiscard]] emulator::TransmitterSample transmitter(std::size_t i, double t_us,
                                                        emulator::Side side) const override;
  void breakpoints(double t0_us, double t1_us, std::vector<double>& out) const override;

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
  [[nodiscard]] const Stencil& stencil_for(std::size_t i, const render::FootprintShape& shape, int qx, int qy) const;

  const Scene& scene_;
  Config config_;
  mutable std::mutex mutex_;
  mutable std::vector<Cache> caches_;
};

}  // namespace evlink::sim
