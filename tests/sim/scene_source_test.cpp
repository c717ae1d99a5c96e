// The scene as the emulator's irradiance source: footprints, modulation sides, breakpoints.
#include "evlink/sim/scene_source.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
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

TEST(SceneSource, BackgroundIsStaticOrRefused) {
  Scenario sc = disk();
  const Scene scene(sc);
  const SceneSource src(scene);
  ASSERT_EQ(src.geometry(), kEvk4Geometry);
  std::vector<float> bg(1280 * 720);
  src.background(bg);
  EXPECT_NEAR(bg[12345], scene.backdrop_lux(), 1e-5 * scene.backdrop_lux());
  sc.camera.rotation_rate_deg_s = Eigen::Vector3d(0.0, 5.0, 0.0);
  const Scene moving(sc);
  EXPECT_THROW(SceneSource{moving}, ConfigError);
  SceneSource::Config c;
  c.allow_dynamic_background = true;
  EXPECT_NO_THROW((SceneSource{moving, c}));
}

}  // namespace
}  // namespace evlink::sim
