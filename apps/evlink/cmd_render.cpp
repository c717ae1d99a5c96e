// evlink render SCENARIO --at T_US -o frame.png [--set key=value ...] [--renderer osmesa|analytic]
//                [--tile x,y,w,h] [--tone log|linear]
// Renders the light reaching the sensor (lux at the sensor, per pixel) at one instant: a PNG a
// person can look at (log tone map: LED, background and blur all visible) or a float TIFF with the
// values themselves. Prints where each transmitter is and what it looks like at that instant.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "evlink/core/error.hpp"
#include "evlink/render/image_io.hpp"
#include "evlink/render/renderer.hpp"
#include "evlink/sim/ground_truth.hpp"
#include "evlink/sim/scenario_loader.hpp"
#include "evlink/sim/scene.hpp"

namespace evlink::cli {

struct RenderOptions {
  std::string scenario;
  double t_us = 0.0;
  std::string output;
  std::vector<std::string> overrides;
  std::string renderer;   // empty: the scenario's choice
  std::string tile;       // "x,y,w,h" or empty
  std::string tone = "log";
};

namespace {

render::PixelRect parse_tile(const std::string& text, const render::Camera& cam) {
  if (text.empty()) return render::full_frame(cam);
  std::istringstream in(text);
  std::vector<long> v;
  std::string part;
  while (std::getline(in, part, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stol(part, &used));
      if (used != part.size()) throw std::invalid_argument(part);
    } catch (const std::exception&) {
      throw ConfigError("--tile", "expected x,y,w,h in integer px, got '" + text + "'");
    }
  }
  if (v.size() != 4 || v[2] <= 0 || v[3] <= 0 || v[2] > 16384 || v[3] > 16384) {
    throw ConfigError("--tile", "expected x,y,w,h with 0 < w, h <= 16384 px, got '" + text + "'");
  }
  return {static_cast<int>(v[0]), static_cast<int>(v[1]), static_cast<int>(v[2]), static_cast<int>(v[3])};
}

}  // namespace

/// Runs `evlink render`; returns the exit code (0). Errors are thrown as evlink::Error.
int run_render(const RenderOptions& o) {
  sim::Scenario scenario = sim::load_scenario(o.scenario, o.overrides);
  if (o.renderer == "osmesa") scenario.render.renderer = sim::RendererKind::kOsMesa;
  if (o.renderer == "analytic") scenario.render.renderer = sim::RendererKind::kAnalytic;
  if (!(o.t_us >= 0.0) || o.t_us > static_cast<double>(scenario.duration_us)) {
    throw ConfigError("--at", "must be within the scenario's duration [0, " + std::to_string(scenario.duration_us) +
                                  "] µs");
  }
  const sim::Scene scene(scenario);
  const render::PixelRect rect = parse_tile(o.tile, scene.camera());
  std::unique_ptr<render::Renderer> renderer = scene.make_renderer();
  std::vector<float> lux(rect.area());
  renderer->render_tile(scene.instant(o.t_us), rect, lux);
  render::write_image(o.output, rect.width, rect.height, lux,
                      o.tone == "linear" ? render::ToneMap::kLinear : render::ToneMap::kLog);

  float lo = lux.front();
  float hi = lux.front();
  for (const float v : lux) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  std::printf("%s at t = %.3f us (%s renderer): %d x %d px at (%d, %d) -> %s\n", scenario.name.c_str(), o.t_us,
              std::string(renderer->name()).c_str(), rect.width, rect.height, rect.x, rect.y, o.output.c_str());
  std::printf("  sensor illuminance %.4g .. %.4g lux, backdrop %.4g lux\n", static_cast<double>(lo),
              static_cast<double>(hi), scene.backdrop_lux());
  for (std::size_t j = 0; j < scene.transmitter_count(); ++j) {
    const sim::TruthSample s = sim::truth_sample(scene, j, o.t_us, false);
    std::printf("  %s: centre (%.3f, %.3f) px, m = %.3f, %s, semi-axes %.2f x %.2f px, peak %.4g lux, range %.2f m\n",
                scene.transmitter(j).config().name.c_str(), s.centre_px.x(), s.centre_px.y(), s.modulation,
                s.bit_index >= 0 ? ("bit " + std::to_string(s.bit_index) + " of char " + std::to_string(s.char_index)).c_str()
                                 : "idle",
                s.semi_axes_px.x(), s.semi_axes_px.y(), s.peak_lux, s.range_m);
  }
  return 0;
}

void add_render_command(CLI::App& app) {
  auto opts = std::make_shared<RenderOptions>();
  CLI::App* cmd = app.add_subcommand("render", "Render the light on the sensor at one instant (lux) to an image");
  cmd->add_option("scenario", opts->scenario, "Scenario YAML file")->required();
  cmd->add_option("--at", opts->t_us, "Instant to render (us; fractions allowed)")->required();
  cmd->add_option("-o,--output", opts->output, "Output image: .png (tone-mapped) or .tif/.tiff (float lux)")
      ->required();
  cmd->add_option("--set", opts->overrides, "Override a scenario key, key=value (repeatable)");
  cmd->add_option("--renderer", opts->renderer, "osmesa or analytic (default: the scenario's render.renderer)")
      ->check(CLI::IsMember({"osmesa", "analytic"}));
  cmd->add_option("--tile", opts->tile, "Render only the pixel rect x,y,w,h (px)");
  cmd->add_option("--tone", opts->tone, "PNG tone map: log or linear")->check(CLI::IsMember({"log", "linear"}));
  cmd->callback([opts] { (void)run_render(*opts); });
}

}  // namespace evlink::cli
