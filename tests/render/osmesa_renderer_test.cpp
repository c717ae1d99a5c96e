// OSMesa-specific behaviour: headless context, float read-back, textured plane, full frame.
#include "evlink/render/osmesa_renderer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "evlink/core/error.hpp"
#include "evlink/render/footprint.hpp"
#include "render_moments.hpp"

namespace evlink::render {
namespace {

std::shared_ptr<Texture> checkerboard(int n, int cell) {
  auto t = std::make_shared<Texture>();
  t->width = n;
  t->height = n;
  t->reflectance.resize(static_cast<std::size_t>(n * n));
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) t->reflectance[static_cast<std::size_t>(y * n + x)] = ((x / cell + y / cell) % 2) ? 0.8f : 0.1f;
  }
  return t;
}

TEST(OsMesaRenderer, CreatesAHeadlessContextAndReadsBackFloats) {
  OsMesaRenderer r;
  SceneInstant s;
  s.background.scene_lux = 1e5;  // far above 1.0: an 8-bit read-back would clip it
  s.background.reflectance = 0.9;
  const PixelRect rect{10, 20, 16, 8};
  std::vector<float> out(rect.area());
  r.render_background(s, rect, out);
  const double expect = sensor_lux_lambertian(s.camera, 1e5, 0.9);
  for (const float v : out) EXPECT_NEAR(v, expect, 1e-5 * expect);
  // A faint value keeps its precision too.
  s.background.scene_lux = 1e-3;
  r.render_background(s, rect, out);
  for (const float v : out) EXPECT_NEAR(v, sensor_lux_lambertian(s.camera, 1e-3, 0.9), 1e-9);
}

TEST(OsMesaRenderer, TexturedPlaneIsVisibleAndMeanPreserving) {
  OsMesaRenderer r;
  SceneInstant s;
  s.camera.focus_distance_m = 4.0;
  s.background.scene_lux = 1000.0;
  s.background.texture = checkerboard(64, 8);
  s.background.plane_centre_w = Eigen::Vector3d(0.0, 0.0, 4.0);
  s.background.plane_width_m = 2.0;
  s.background.plane_height_m = 2.0;
  // The plane spans ±411 px around the centre (639.5, 359.5); a 128×128 tile in its middle.
  const PixelRect rect{576, 296, 128, 128};
  std::vector<float> out(rect.area());
  r.render_background(s, rect, out);
  const auto [lo, hi] = std::minmax_element(out.begin(), out.end());
  const double dark = sensor_lux_lambertian(s.camera, 1000.0, 0.1);
  const double bright = sensor_lux_lambertian(s.camera, 1000.0, 0.8);
  EXPECT_NEAR(*lo, dark, 0.05 * dark);      // checker cells are ~51 px wide: both levels appear
  EXPECT_NEAR(*hi, bright, 0.05 * bright);
  double mean = 0.0;
  for (const float v : out) mean += v;
  mean /= static_cast<double>(out.size());
  EXPECT_NEAR(mean, 0.5 * (dark + bright), 0.1 * (dark + bright));
  // Outside the plane: the uniform backdrop.
  const PixelRect corner{0, 0, 8, 8};
  std::vector<float> c(corner.area());
  r.render_background(s, corner, c);
  for (const float v : c) EXPECT_NEAR(v, sensor_lux_lambertian(s.camera, 1000.0, s.background.reflectance), 1e-3);
}

TEST(OsMesaRenderer, DefocusedPlaneEdgeIsBlurred) {
  OsMesaRenderer::Config cfg;
  cfg.max_aperture_samples = 64;
  OsMesaRenderer r(cfg);
  SceneInstant s;
  s.camera.focus_distance_m = 0.5;   // the plane at 4 m is out of focus
  s.background.scene_lux = 1000.0;
  s.background.texture = checkerboard(2, 1);
  s.background.plane_centre_w = Eigen::Vector3d(0.0, 0.0, 4.0);
  s.background.plane_width_m = 2.0;
  s.background.plane_height_m = 2.0;
  const double rd = defocus_radius_px(s.camera, 4.0);
  ASSERT_GT(rd, 3.0);
  // Across the vertical edge at x = 640 (cells 0.1 | 0.8 in the top half):
  const PixelRect row{600, 200, 80, 1};
  std::vector<float> out(row.area());
  r.render_background(s, row, out);
  const double dark = sensor_lux_lambertian(s.camera, 1000.0, 0.1);
  const double bright = sensor_lux_lambertian(s.camera, 1000.0, 0.8);
  int transition = 0;
  for (const float v : out) transition += (v > dark + 0.05 * (bright - dark) && v < bright - 0.05 * (bright - dark));
  EXPECT_GE(transition, static_cast<int>(std::floor(1.5 * rd)));  // a sharp edge has ~2 such pixels
}

TEST(OsMesaRenderer, FullFrameRendersTheLedOnTheBackground) {
  OsMesaRenderer r;
  SceneInstant s;
  Emitter e;
  e.position_w = backproject(s.camera, s.pose, {900.25, 200.35}, 3.0);
  e.intensity_cd = 0.5;
  s.transmitters.push_back(e);
  s.modulation.push_back(1.0);
  const std::vector<float> frame = r.render_frame(s);
  ASSERT_EQ(frame.size(), 1280u * 720u);
  const auto peak = std::max_element(frame.begin(), frame.end()) - frame.begin();
  EXPECT_EQ(peak % 1280, 900);
  EXPECT_EQ(peak / 1280, 200);
  const double bg = sensor_lux_lambertian(s.camera, s.background.scene_lux, s.background.reflectance);
  EXPECT_NEAR(frame[0], bg, 1e-4 * bg);
  const PixelRect win{880, 180, 40, 40};
  std::vector<float> tile(win.area());
  for (int j = 0; j < win.height; ++j) {
    for (int i = 0; i < win.width; ++i) {
      tile[static_cast<std::size_t>(j * win.width + i)] =
          frame[static_cast<std::size_t>((win.y + j) * 1280 + win.x + i)];
    }
  }
  const testing::TileMoments m = testing::tile_moments(tile, win, bg);
  const FootprintShape shape = footprint_shape(s.camera, s.pose, e);
  EXPECT_NEAR(m.sum, shape.flux_lux_px2, 0.01 * shape.flux_lux_px2);
  EXPECT_NEAR(m.mean.x(), 900.25, 0.05);
  EXPECT_NEAR(m.mean.y(), 200.35, 0.05);
}

TEST(OsMesaRenderer, TinyDistantLedKeepsFluxAndCentroid) {
  OsMesaRenderer r;
  SceneInstant s;
  s.camera.focus_distance_m = 60.0;
  Emitter e;
  e.position_w = backproject(s.camera, s.pose, {640.37, 360.81}, 60.0);  // 0.07 px emitter
  e.intensity_cd = 2.0;
  s.transmitters.push_back(e);
  s.modulation.push_back(1.0);
  const PixelRect rect{624, 344, 32, 32};
  std::vector<float> out(rect.area());
  r.render_footprint(s, 0, rect, out);
  const testing::TileMoments m = testing::tile_moments(out, rect);
  const FootprintShape shape = footprint_shape(s.camera, s.pose, e);
  EXPECT_NEAR(m.sum, shape.flux_lux_px2, 1e-3 * shape.flux_lux_px2);
  EXPECT_NEAR(m.mean.x(), 640.37, 0.01);
  EXPECT_NEAR(m.mean.y(), 360.81, 0.01);
}

TEST(OsMesaRenderer, ValidatesItsConfig) {
  OsMesaRenderer::Config c;
  c.supersample = 0;
  EXPECT_THROW(OsMesaRenderer{c}, ConfigError);
  c = OsMesaRenderer::Config{};
  c.max_aperture_samples = 1;
  EXPECT_THROW(OsMesaRenderer{c}, ConfigError);
}

}  // namespace
}  // namespace evlink::render
