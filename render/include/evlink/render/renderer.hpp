// The rendering interface: the light reaching a rectangle of pixels at an exact instant.
//
// Unit: the mean illuminance over each pixel's area at the sensor, in lux (see camera.hpp;
// kElectronsPerLuxSecond converts to photo-electrons/s). Output is row-major over the rect, top
// row first; pixels outside the array are rendered like any other (the scene continues).
//
// The light is additive (scene_instant.hpp): render_tile = render_background + Σ_j m_j ·
// render_footprint(j). The footprint alone lets the emulator treat the modulated part exactly.
#pragma once

#include <cstddef>
#include <span>
#include <string_view>
#include <vector>

#include "evlink/render/scene_instant.hpp"

namespace evlink::render {

class Renderer {
 public:
  virtual ~Renderer() = default;
  Renderer() = default;
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Short name ("osmesa", "analytic").
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;

  /// Background B: backdrop, textured plane and distractor lights, without the transmitters (lux).
  virtual void render_background(const SceneInstant& scene, PixelRect rect, std::span<float> out) = 0;

  /// Footprint F_j of transmitter j at full intensity (m_j = 1), without background (lux).
  virtual void render_footprint(const SceneInstant& scene, std::size_t transmitter, PixelRect rect,
                                std::span<float> out) = 0;

  /// Everything: B + Σ_j m_j F_j (lux). The default composes the two calls above.
  virtual void render_tile(const SceneInstant& scene, PixelRect rect, std::span<float> out);

  /// render_tile over the whole array.
  [[nodiscard]] std::vector<float> render_frame(const SceneInstant& scene);
};

/// Throws std::invalid_argument unless out.size() == rect.area() and the rect is non-empty.
void check_output(PixelRect rect, std::span<const float> out);

}  // namespace evlink::render
