// The scene as the emulator's irradiance source: footprints, modulation sides, breakpoints.
#include "evlink/sim/scene_source.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>

#include "evlink/core/error.hpp"
#include "evlink/sim/scenario_loader.hpp"

namespace evlink::sim {
namespace {

namespace fs = std::filesystem;

Scenario disk() {
  Scenario s = load_scenario(fs::path(EVLINK_SOURCE_DIR) / "scenarios/paper/disk.yaml");
  s.duration_us = 20'000;
  return s;
}

TEST(SceneSource, FootprintAtPixelCentresIsThePixelIntegratedStencil) {
  const Scene scene(disk());
  const SceneSource src(scene);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0.0, 20'000.0);
  for (int trial = 0; trial < 200; ++trial) {
    const double t = u(rng);
    const emulator::TransmitterSample s = src.transmitter(0, t, emulator::Side::kAfter);
    const render::FootprintShape shape = scene.transmitter(0).footprint(t);
    ASSERT_EQ(s.x_px, shape.centre_px.x());
    const render::PixelRect box = render::footprint_bounds(shape);
    std::vector<float> exact(box.area(), 0.0f);
    render::add_footprint(shape, box, exact);
    double sum = 0.0;
    double peak = 0.0;
    double max_err = 0.0;
    for (int j = 0; j < box.height; ++j) {
      for (int i = 0; i < box.width; ++i) {
        const double v = s.footprint(box.x + i - s.x_px, box.y + j - s.y_px) * s.stencil.scale;
        const double e = exact[static_cast<std::size_t>(j * box.width + i)];
        sum += v;
        peak = std::max(peak, e);
        max_err = std::max(max_err, std::abs(v - e));
      }
    }
    EXPECT_NEAR(sum, shape.flux_lux_px2, 2e-3 * shape.flux_lux_px2) << "t " << t;
    EXPECT_LT(max_err, 0.03 * peak) << "t " << t;  // residual phase ≤ 1/64 px, bilinear
  }
}

TEST(SceneSource, ModulationSidesAndBreakpoints) {
  Scenario sc = disk();
  sc.transmitters[0].rise_time_us = 0.0;
  sc.transmitters[0].fall_time_us = 0.0;
  const Scene scene(sc);
  const SceneSource src(scene);
  std::vector<double> b;
  src.breakpoints(0.0, 20'000.0, b);
  ASSERT_FALSE(b.empty());
  for (const double t : b) {
    const double before = src.transmitter(0, t, emulator::Side::kBefore).modulation;
    const double after = src.transmitter(0, t, emulator::Side::kAfter).modulation;
    EXPECT_EQ(std::abs(after - before), 1.0) << t;  // zero ramps: every breakpoint is a full step
  }
  std::vector<double> inner;
  src.breakpoints(b[0], b[2], inner);
  EXPECT_EQ(inner, std::vector<double>{b[1]});  // open interval
}

TEST(SceneSource, AUniformBackdropStaysStaticWhenTheCameraMoves) {
  Scenario sc = disk();
  const Scene scene(sc);
  const SceneSource src(scene);
  ASSERT_EQ(src.geometry(), kEvk4Geometry);
  std::vector<float> bg(1280 * 720);
  src.background(bg);
  EXPECT_NEAR(bg[12345], scene.backdrop_lux(), 1e-5 * scene.backdrop_lux());
  EXPECT_FALSE(src.background_dynamic());
  // A backdrop at infinity looks the same from every pose: still static (and sparse).
  sc.camera.rotation_rate_deg_s = Eigen::Vector3d(0.0, 5.0, 0.0);
  const Scene moving(sc);
  const SceneSource moving_src(moving);
  EXPECT_FALSE(moving_src.background_dynamic());
  EXPECT_EQ(moving_src.background_speed_px_s(), 0.0);
}

// The ego-motion scenario with a short run and a cheap lens (2 aperture samples).
Scenario panning_wall(Eigen::Vector3d rate_deg_s, Eigen::Vector3d velocity_m_s) {
  Scenario s = load_scenario(fs::path(EVLINK_SOURCE_DIR) / "scenarios/paper/ego_motion.yaml");
  s.duration_us = 20'000;
  s.render.max_aperture_samples = 2;
  s.camera.rotation_rate_deg_s = rate_deg_s;
  s.camera.velocity_m_s = velocity_m_s;
  return s;
}

double mean_abs_difference(const std::vector<float>& a, const std::vector<float>& b, int dx, int margin) {
  double sum = 0.0;
  long n = 0;
  for (int y = margin; y < 720 - margin; ++y) {
    for (int x = margin; x < 1280 - margin; ++x) {
      sum += std::abs(static_cast<double>(a[static_cast<std::size_t>(y) * 1280 + x]) -
                      static_cast<double>(b[static_cast<std::size_t>(y) * 1280 + x + dx]));
      ++n;
    }
  }
  return sum / static_cast<double>(n);
}

TEST(SceneSource, ATexturedWallMovesWithTheCameraAsTheWarpPredicts) {
  // Yaw at 100 deg/s: after 10 ms the camera has turned 1 deg, and the wall moves by
  // f·tan(1°) ≈ 28.7 px near the principal point (to the left for a turn to the right, +y body axis).
  const Scene scene(panning_wall(Eigen::Vector3d(0.0, 100.0, 0.0), Eigen::Vector3d::Zero()));
  const SceneSource src(scene);
  ASSERT_TRUE(src.background_dynamic());
  const double f_px = scene.camera().focal_length_mm * 1e3 / scene.camera().pixel_pitch_um;
  EXPECT_GE(src.background_speed_px_s(), 100.0 * std::numbers::pi / 180.0 * f_px);
  std::vector<float> b0(1280 * 720), b_static(1280 * 720), b1(1280 * 720);
  src.background_at(0.0, b0);
  src.background(b_static);
  // At t = 0 the warp is the identity on the reference (rendered with a margin).
  double mean = 0.0;
  for (const float v : b_static) mean += v;
  mean /= static_cast<double>(b_static.size());
  EXPECT_LT(mean_abs_difference(b0, b_static, 0, 0), 0.02 * mean);
  src.background_at(10'000.0, b1);
  const int shift = static_cast<int>(std::lround(f_px * std::tan(std::numbers::pi / 180.0)));
  // Central band: b1(x) = b0(x + shift) within interpolation error, far better than unshifted.
  const double shifted = mean_abs_difference(b1, b0, shift, 200);
  const double unshifted = mean_abs_difference(b1, b0, 0, 200);
  EXPECT_LT(shifted, 0.25 * unshifted) << shifted << " vs " << unshifted;
  EXPECT_LT(shifted, 0.03 * mean);
}

TEST(SceneSource, ATranslatingCameraSeesTheWallSlideByTheParallaxOfItsDistance) {
  // 1 m/s sideways past a wall 6 m away: 10 ms → 1 cm → f·0.01/6 ≈ 2.7 px... use 20 m/s: 0.2 m → 54.9 px.
  const Scene scene(panning_wall(Eigen::Vector3d::Zero(), Eigen::Vector3d(20.0, 0.0, 0.0)));
  const SceneSource src(scene);
  ASSERT_TRUE(src.background_dynamic());
  const double f_px = scene.camera().focal_length_mm * 1e3 / scene.camera().pixel_pitch_um;
  const double wall_m = scene.scenario().background.texture->distance_m;
  std::vector<float> b0(1280 * 720), b1(1280 * 720);
  src.background_at(0.0, b0);
  src.background_at(10'000.0, b1);
  const int shift = static_cast<int>(std::lround(f_px * 0.2 / wall_m));
  const double shifted = mean_abs_difference(b1, b0, shift, 200);
  const double unshifted = mean_abs_difference(b1, b0, 0, 200);
  EXPECT_LT(shifted, 0.25 * unshifted) << shifted << " vs " << unshifted;
}

}  // namespace
}  // namespace evlink::sim
