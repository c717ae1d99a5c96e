// Default composition of the renderer interface.
#include "evlink/render/renderer.hpp"

#include <stdexcept>
#include <string>

namespace evlink::render {

void check_output(PixelRect rect, std::span<const float> out) {
  if (rect.width <= 0 || rect.height <= 0) throw std::invalid_argument("render: empty pixel rect");
  if (out.size() != rect.area()) {
    throw std::invalid_argument("render: output span has " + std::to_string(out.size()) + " values, rect needs " +
                                std::to_string(rect.area()));
  }
}

void Renderer::render_tile(const SceneInstant& scene, PixelRect rect, std::span<float> out) {
  check_output(rect, out);
  render_background(scene, rect, out);
  std::vector<float> tmp(out.size());
  for (std::size_t j = 0; j < scene.transmitters.size(); ++j) {
    const double m = j < scene.modulation.size() ? scene.modulation[j] : 1.0;
    if (m == 0.0) continue;
    render_footprint(scene, j, rect, tmp);
    for (std::size_t k = 0; k < out.size(); ++k) out[k] += static_cast<float>(m * tmp[k]);
  }
}

std::vector<float> Renderer::render_frame(const SceneInstant& scene) {
  const PixelRect rect = full_frame(scene.camera);
  std::vector<float> out(rect.area());
  render_tile(scene, rect, out);
  return out;
}

}  // namespace evlink::render
