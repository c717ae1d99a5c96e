// Rendering cost: OSMesa full frame and tiles, closed-form footprint per pixel.
#include <benchmark/benchmark.h>

#include <vector>

#include "evlink/render/analytic_renderer.hpp"
#include "evlink/render/footprint.hpp"
#include "evlink/render/osmesa_renderer.hpp"

namespace {

using namespace evlink::render;

SceneInstant scene(bool textured, double focus_m) {
  SceneInstant s;
  s.camera.focus_distance_m = focus_m;
  Emitter e;
  e.position_w = backproject(s.camera, s.pose, {640.3, 360.7}, 3.0);
  e.intensity_cd = 0.08;
  s.transmitters.push_back(e);
  s.modulation.push_back(1.0);
  if (textured) {
    auto t = std::make_shared<Texture>();
    t->width = 256;
    t->height = 256;
    t->reflectance.resize(256 * 256);
    for (std::size_t k = 0; k < t->reflectance.size(); ++k) t->reflectance[k] = static_cast<float>((k * 2654435761u) % 1000) / 1000.0f;
    s.background.texture = t;
    s.background.plane_centre_w = Eigen::Vector3d(0.0, 0.0, 6.0);
    s.background.plane_width_m = 8.0;
    s.background.plane_height_m = 8.0;
  }
  return s;
}

// arg 0: textured plane; arg 1: LED in focus (0) or defocused (1, ~1.5 px → 16 lens samples).
void bm_osmesa_frame(benchmark::State& state) {
  OsMesaRenderer::Config c;
  c.max_aperture_samples = 16;
  OsMesaRenderer r(c);
  const SceneInstant s = scene(state.range(0) != 0, state.range(1) != 0 ? 1.0 : 3.0);
  std::vector<float> out(1280 * 720);
  for (auto _ : state) {
    r.render_tile(s, PixelRect{0, 0, 1280, 720}, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["lens_samples"] = r.last_aperture_samples();
  state.counters["supersample"] = r.last_supersample();
  state.SetItemsProcessed(state.iterations() * 1280 * 720);
}
BENCHMARK(bm_osmesa_frame)->Args({0, 0})->Args({1, 0})->Args({1, 1})->Unit(benchmark::kMillisecond);

void bm_osmesa_tile(benchmark::State& state) {
  OsMesaRenderer r;
  const SceneInstant s = scene(state.range(1) != 0, 3.0);
  const int n = static_cast<int>(state.range(0));
  const PixelRect rect{640 - n / 2, 360 - n / 2, n, n};
  std::vector<float> out(rect.area());
  for (auto _ : state) {
    r.render_tile(s, rect, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * n * n);
}
BENCHMARK(bm_osmesa_tile)->Args({64, 0})->Args({64, 1})->Args({128, 1})->Unit(benchmark::kMicrosecond);

// Closed-form footprint: ns per pixel of its support box (items = pixels).
void bm_analytic_footprint(benchmark::State& state) {
  SceneInstant s = scene(false, 3.0);
  s.camera.lens_blur_sigma_px = static_cast<double>(state.range(0)) / 10.0;
  const FootprintShape shape = footprint_shape(s.camera, s.pose, s.transmitters[0]);
  const PixelRect rect = footprint_bounds(shape);
  std::vector<float> out(rect.area());
  for (auto _ : state) {
    add_footprint(shape, rect, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["box_px"] = static_cast<double>(rect.area());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(rect.area()));
}
BENCHMARK(bm_analytic_footprint)->Arg(5)->Arg(10)->Arg(20);

}  // namespace

BENCHMARK_MAIN();
