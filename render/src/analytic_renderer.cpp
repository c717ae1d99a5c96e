// Closed-form renderer; equations in analytic_renderer.hpp and footprint.hpp.
#include "evlink/render/analytic_renderer.hpp"

#include <algorithm>
#include <stdexcept>

#include "evlink/core/error.hpp"
#include "evlink/render/footprint.hpp"

namespace evlink::render {

bool AnalyticRenderer::supports(const SceneInstant& scene) noexcept { return scene.background.texture == nullptr; }

void AnalyticRenderer::render_background(const SceneInstant& scene, PixelRect rect, std::span<float> out) {
  check_output(rect, out);
  if (!supports(scene)) {
    throw ConfigError("background.texture",
                      "the analytic renderer supports a uniform background only (use renderer: osmesa)");
  }
  const double b = sensor_lux_lambertian(scene.camera, scene.background.scene_lux, scene.background.reflectance);
  std::fill(out.begin(), out.end(), static_cast<float>(b));
  for (const Emitter& d : scene.distractors) {
    add_footprint(footprint_shape(scene.camera, scene.pose, d), rect, out);
  }
}

void AnalyticRenderer::render_footprint(const SceneInstant& scene, std::size_t transmitter, PixelRect rect,
                                        std::span<float> out) {
  check_output(rect, out);
  if (transmitter >= scene.transmitters.size()) throw std::out_of_range("render_footprint: no such transmitter");
  std::fill(out.begin(), out.end(), 0.0f);
  add_footprint(footprint_shape(scene.camera, scene.pose, scene.transmitters[transmitter]), rect, out);
}

}  // namespace evlink::render
