// Both renderers, same properties (typed tests): photometry, defocus, background, agreement.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "evlink/core/error.hpp"
#include "evlink/render/analytic_renderer.hpp"
#include "evlink/render/footprint.hpp"
#include "evlink/render/osmesa_renderer.hpp"
#include "render_moments.hpp"

namespace evlink::render {
namespace {

using testing::tile_moments;

SceneInstant one_led(double range_m, const Eigen::Vector2d& uv, double focus_m = 5.0, double f_number = 2.8) {
  SceneInstant s;
  s.camera.focus_distance_m = focus_m;
  s.camera.f_number = f_number;
  Emitter e;
  e.position_w = backproject(s.camera, s.pose, uv, range_m);
  e.intensity_cd = 0.08;
  e.diameter_m = 0.005;
  s.transmitters.push_back(e);
  s.modulation.push_back(1.0);
  return s;
}

PixelRect around(const Eigen::Vector2d& c, int half) {
  return {static_cast<int>(std::floor(c.x())) - half, static_cast<int>(std::floor(c.y())) - half, 2 * half, 2 * half};
}

template <typename R>
std::unique_ptr<Renderer> make() {
  return std::make_unique<R>();
}

template <typename R>
class RendererTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { renderer_ = make<R>(); }
  static void TearDownTestSuite() { renderer_.reset(); }
  static std::unique_ptr<Renderer> renderer_;
};
template <typename R>
std::unique_ptr<Renderer> RendererTest<R>::renderer_;

using Renderers = ::testing::Types<AnalyticRenderer, OsMesaRenderer>;
TYPED_TEST_SUITE(RendererTest, Renderers);

TYPED_TEST(RendererTest, FootprintFluxFollowsTheInverseSquareLaw) {
  // GIVEN the same LED at several ranges, in focus
  double flux_times_d2 = 0.0;
  for (const double d : {2.0, 5.0, 15.0, 60.0}) {
    const SceneInstant s = one_led(d, {640.3, 360.6}, d);
    const PixelRect r = around({640.3, 360.6}, 16);
    std::vector<float> out(r.area());
    // WHEN its footprint is rendered
    this->renderer_->render_footprint(s, 0, r, out);
    const double dist = to_camera(s.pose, s.transmitters[0].position_w).norm();
    const double k = tile_moments(out, r).sum * dist * dist;
    // THEN flux × d² is constant and equals the photometric prediction
    if (flux_times_d2 == 0.0) flux_times_d2 = k;
    EXPECT_NEAR(k, flux_times_d2, 1e-3 * flux_times_d2) << d << " m";
    EXPECT_NEAR(k, point_flux_lux_px2(s.camera, 0.08, 1.0), 1e-3 * k) << d << " m";
  }
}

TYPED_TEST(RendererTest, DefocusRadiusFromTheRenderedBlurScalesWithOneOverFNumber) {
  // GIVEN an LED at 1 m with the lens focused at 4 m
  for (const double n : {2.8, 4.0, 5.6, 8.0}) {
    SceneInstant s = one_led(1.0, {640.5, 360.5}, 4.0, n);
    s.transmitters[0].diameter_m = 0.0005;
    const FootprintShape shape = footprint_shape(s.camera, s.pose, s.transmitters[0]);
    const PixelRect r = around({640.5, 360.5}, 24);
    std::vector<float> out(r.area());
    this->renderer_->render_footprint(s, 0, r, out);
    // WHEN the pillbox radius is recovered from the variance: R²/4 = var − σ² − emitter − 1/12
    const testing::TileMoments m = tile_moments(out, r);
    const double sigma = psf_sigma_px(s.camera);
    const double emitter = std::pow(shape.emitter_semi_major_px, 2) / 4.0;
    const double var = 0.5 * (m.cov(0, 0) + m.cov(1, 1));
    const double radius = 2.0 * std::sqrt(var - sigma * sigma - emitter - 1.0 / 12.0);
    // THEN it matches the thin-lens radius, which is ∝ 1/N
    EXPECT_NEAR(radius, defocus_radius_px(s.camera, 1.0), 0.03 * defocus_radius_px(s.camera, 1.0)) << "f/" << n;
  }
}

TYPED_TEST(RendererTest, UniformBackgroundIsTheCameraEquation) {
  SceneInstant s = one_led(5.0, {100.0, 100.0});
  s.background.scene_lux = 10000.0;
  s.background.reflectance = 0.5;
  const PixelRect r{600, 300, 32, 32};
  std::vector<float> out(r.area());
  this->renderer_->render_background(s, r, out);
  const double expect = 0.5 * 10000.0 * s.camera.transmission / (4.0 * 2.8 * 2.8);
  for (const float v : out) EXPECT_NEAR(v, expect, 1e-5 * expect);
}

TYPED_TEST(RendererTest, TileIsBackgroundPlusModulatedFootprints) {
  SceneInstant s = one_led(3.0, {640.2, 360.1});
  Emitter second = s.transmitters[0];
  second.position_w = backproject(s.camera, s.pose, {650.7, 362.4}, 4.0);
  s.transmitters.push_back(second);
  s.modulation = {0.25, 0.8};
  Emitter lamp;
  lamp.position_w = backproject(s.camera, s.pose, {630.0, 350.0}, 10.0);
  lamp.intensity_cd = 5.0;
  lamp.diameter_m = 0.05;
  s.distractors.push_back(lamp);
  const PixelRect r{616, 336, 48, 48};
  std::vector<float> tile(r.area());
  std::vector<float> bg(r.area());
  std::vector<float> f0(r.area());
  std::vector<float> f1(r.area());
  this->renderer_->render_tile(s, r, tile);
  this->renderer_->render_background(s, r, bg);
  this->renderer_->render_footprint(s, 0, r, f0);
  this->renderer_->render_footprint(s, 1, r, f1);
  for (std::size_t k = 0; k < tile.size(); ++k) {
    const double expect = bg[k] + 0.25 * f0[k] + 0.8 * f1[k];
    EXPECT_NEAR(tile[k], expect, 1e-4 * expect + 1e-6);
  }
}

TYPED_TEST(RendererTest, RejectsMismatchedOutput) {
  const SceneInstant s = one_led(5.0, {640.0, 360.0});
  std::vector<float> out(10);
  EXPECT_THROW(this->renderer_->render_tile(s, PixelRect{0, 0, 4, 4}, out), std::invalid_argument);
  EXPECT_THROW(this->renderer_->render_footprint(s, 3, PixelRect{0, 0, 2, 5}, out), std::out_of_range);
}

// The two implementations agree on the same scene: centroid < 0.05 px, flux < 1 %.
TEST(RendererAgreement, OsMesaAndAnalyticAgreeOnCentroidAndFlux) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  AnalyticRenderer analytic;
  OsMesaRenderer::Config cfg;
  cfg.max_aperture_samples = 32;
  OsMesaRenderer osmesa(cfg);
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Vector2d uv(600.0 + 80.0 * u(rng), 330.0 + 60.0 * u(rng));
    const double range = 0.8 + 30.0 * u(rng);
    SceneInstant s = one_led(range, uv, 0.8 + 10.0 * u(rng), 2.8 + 5.2 * u(rng));
    s.camera.lens_blur_sigma_px = 0.55 + 1.0 * u(rng);  // ≥ 0.5 px: no pixel locking (footprint_test)
    s.transmitters[0].tilt_rad = trial % 2 == 0 ? 1.2 * u(rng) : 0.0;
    s.transmitters[0].tilt_axis_rad = 3.0 * u(rng);
    if (trial % 4 == 1) s.transmitters[0].profile = {RadialRing{0.4, 4.0}, RadialRing{1.0, 1.0}};
    const FootprintShape shape = footprint_shape(s.camera, s.pose, s.transmitters[0]);
    if (shape.defocus_radius_px > 12.0) continue;
    const int half = static_cast<int>(std::ceil(shape.support_radius_px() + shape.defocus_radius_px)) + 2;
    const PixelRect r = around(uv, std::min(half, 64));
    std::vector<float> a(r.area());
    std::vector<float> o(r.area());
    analytic.render_footprint(s, 0, r, a);
    osmesa.render_footprint(s, 0, r, o);
    const testing::TileMoments ma = tile_moments(a, r);
    const testing::TileMoments mo = tile_moments(o, r);
    EXPECT_NEAR(mo.sum, ma.sum, 0.01 * ma.sum) << "trial " << trial;
    EXPECT_NEAR(mo.mean.x(), ma.mean.x(), 0.05) << "trial " << trial;
    EXPECT_NEAR(mo.mean.y(), ma.mean.y(), 0.05) << "trial " << trial;
    EXPECT_NEAR(ma.mean.x(), shape.centre_px.x(), 0.01) << "trial " << trial;
    EXPECT_NEAR(ma.mean.y(), shape.centre_px.y(), 0.01) << "trial " << trial;
  }
}

TEST(AnalyticRenderer, RefusesATexturedBackground) {
  SceneInstant s = one_led(5.0, {640.0, 360.0});
  auto tex = std::make_shared<Texture>();
  tex->width = 2;
  tex->height = 2;
  tex->reflectance = {0.1f, 0.2f, 0.3f, 0.4f};
  s.background.texture = tex;
  EXPECT_FALSE(AnalyticRenderer::supports(s));
  AnalyticRenderer r;
  std::vector<float> out(4);
  EXPECT_THROW(r.render_background(s, PixelRect{0, 0, 2, 2}, out), ConfigError);
}

}  // namespace
}  // namespace evlink::render
