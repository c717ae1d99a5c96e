// OSMesa (Mesa llvmpipe, headless) renderer: the scene as 3-D geometry seen through the camera
// intrinsics, rendered into 32-bit float framebuffers and read back as floats (never 8-bit).
//
// Pipeline for a pixel rect R grown by a margin M (5 σ + 2 px, so that blur near the border sees
// the light outside):
//  1. Defocus by lens sampling (accumulation depth of field): for N lens points a_k (a Vogel
//     spiral on the unit disk, in ± pairs so the sample mean is exactly 0 and E|a|² = ½ as for the
//     uniform disk) the scene is drawn with the sheared projection of lens point a_k·A, which
//     shifts a point at depth z by δ = f_px k A a_k (1/Z_f − 1/z) (camera.hpp) and leaves the focus
//     plane fixed; passes are accumulated with weight 1/N (additive float blending). Every point's
//     image thus becomes the defocus pillbox R_d(z) of its own depth. N = 1 when all R_d <
//     min_defocus_px, else ≈ 2π R_d,max², even, ≤ max_aperture_samples.
//  2. Background at native resolution (plus margin): the backdrop (uniform, at infinity) is the
//     clear value ρ E T/(4N²); the textured plane is a world-space quad whose fragments add
//     (ρ_tex·gain − ρ) E T/(4N²), texture minified with mip-maps. The Gaussian lens blur σ is then
//     applied as two separable passes with pixel-integrated weights Φ((k+½)/σ) − Φ((k−½)/σ),
//     normalised (flux-conserving). A plane defocused by less than 1 px is drawn once and its
//     pillbox folded into this Gaussian with the same variance (σ² + R_d²/4).
//  3. Emitters (LEDs, distractors) at s×s sub-samples per pixel, inside their bounding box only:
//     per lens sample a screen-aligned quad whose fragment shader evaluates, for each profile disk
//     (uniform ellipse a×b, local coordinates l), the exact Gaussian-blurred value
//       (E ⊛ G_σ)(l) = ∫ φ((l_v − b sin θ)/σ)/σ [Φ((l_u + a cos θ)/σ) − Φ((l_u − a cos θ)/σ)] b cos θ dθ
//     (16-point Gauss–Legendre over the ±7σ window; Φ by Abramowitz & Stegun 7.1.26), scaled to
//     the emitter's flux / (π a b). The field is smooth at ≥ 2 sub-samples per σ, so sampling keeps
//     flux and centroid (Poisson summation) even for a 0.05 px LED. The s×s blocks are then
//     box-averaged (pixel-area integration) and added onto the background.
//  4. glReadPixels(GL_FLOAT) of R.
// The closed-form AnalyticRenderer agrees on an emitter's centroid (< 0.05 px) and flux (< 1 %);
// the shapes differ only by the moment-combined defocus there versus the sampled pillbox here.
#pragma once

#include <memory>

#include "evlink/render/renderer.hpp"

namespace evlink::render {

class OsMesaRenderer final : public Renderer {
 public:
  struct Config {
    int supersample = 4;                ///< sub-samples per pixel side, 1..16 (reduced for large rects)
    int max_aperture_samples = 64;      ///< lens samples for defocus, 2..4096
    double min_defocus_px = 0.05;       ///< below this defocus radius the lens is a pinhole (px)
    double max_supersampled_mpx = 24.0; ///< cap on (W+2M)(H+2M)s² (million samples)
  };

  /// Creates the headless GL 3.3 core context. Throws evlink::Error when OSMesa cannot.
  explicit OsMesaRenderer(const Config& config);
  OsMesaRenderer();
  ~OsMesaRenderer() override;

  [[nodiscard]] std::string_view name() const noexcept override { return "osmesa"; }
  [[nodiscard]] const Config& config() const noexcept { return config_; }
  /// Lens samples and sub-sampling factor used by the last render call.
  [[nodiscard]] int last_aperture_samples() const noexcept;
  [[nodiscard]] int last_supersample() const noexcept;

  void render_background(const SceneInstant& scene, PixelRect rect, std::span<float> out) override;
  void render_footprint(const SceneInstant& scene, std::size_t transmitter, PixelRect rect,
                        std::span<float> out) override;
  void render_tile(const SceneInstant& scene, PixelRect rect, std::span<float> out) override;

 private:
  struct Impl;
  Config config_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace evlink::render
