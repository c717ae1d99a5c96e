// Closed-form renderer: a uniform Lambertian backdrop plus emitter footprints evaluated with
// footprint.hpp (emitter ⊛ defocus pillbox, moment-combined, ⊛ Gaussian, integrated over each
// pixel). Exact photometry (camera.hpp), no rasterisation: for tests and for fast sweeps.
// Scenes with a textured background plane are refused (ConfigError): use OsMesaRenderer.
//
//   B(pixel) = ρ E_scene T / (4 N²) + Σ_distractors F_d(pixel)
//   F_j(pixel) = add_footprint(footprint_shape(camera, pose, emitter_j))
#pragma once

#include "evlink/render/renderer.hpp"

namespace evlink::render {

class AnalyticRenderer final : public Renderer {
 public:
  AnalyticRenderer() = default;

  [[nodiscard]] std::string_view name() const noexcept override { return "analytic"; }
  /// True when the scene has no textured plane.
  [[nodiscard]] static bool supports(const SceneInstant& scene) noexcept;

  void render_background(const SceneInstant& scene, PixelRect rect, std::span<float> out) override;
  void render_footprint(const SceneInstant& scene, std::size_t transmitter, PixelRect rect,
                        std::span<float> out) override;
};

}  // namespace evlink::render
