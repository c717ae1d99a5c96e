// Ground truth: sampling instants, consistency with the renderers, files.
#include "evlink/sim/ground_truth.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "evlink/render/analytic_renderer.hpp"
#include "evlink/render/osmesa_renderer.hpp"
#include "evlink/sim/scenario_loader.hpp"
#include "testing/shared_data.hpp"

namespace evlink::sim {
namespace {

namespace fs = std::filesystem;

Scenario disk(double duration_us = 30'000.0) {
  Scenario s = load_scenario(fs::path(EVLINK_SOURCE_DIR) / "scenarios/paper/disk.yaml");
  s.duration_us = static_cast<TimeUs>(duration_us);
  return s;
}

TEST(GroundTruth, SamplesEveryIntervalAndExactlyAtEveryBitEdge) {
  Scenario s = disk();
  s.transmitters[0].bit_rate_hz = 3125.0;  // 320 µs bits
  s.transmitters.push_back(s.transmitters[0]);
  s.transmitters[1].bit_rate_hz = 504.0;   // edges between integer µs
  const Scene scene(s);
  const GroundTruth g = make_ground_truth(scene);
  for (std::size_t j = 0; j < 2; ++j) {
    std::vector<double> t;
    for (const TruthSample& x : g.samples) {
      if (x.transmitter == j) t.push_back(x.t_us);
    }
    ASSERT_FALSE(t.empty());
    for (std::size_t k = 1; k < t.size(); ++k) ASSERT_LE(t[k] - t[k - 1], 100.0 + 1e-9);
    for (const double e : scene.transmitter(j).bit_edges()) {
      if (e >= static_cast<double>(s.duration_us)) continue;
      ASSERT_TRUE(std::binary_search(t.begin(), t.end(), e)) << "edge " << e;
    }
  }
  for (std::size_t k = 1; k < g.samples.size(); ++k) ASSERT_LE(g.samples[k - 1].t_us, g.samples[k].t_us);
}

TEST(GroundTruth, BitAndCharacterIndicesMatchTheText) {
  const Scene scene(disk(60'000.0));
  const GroundTruth g = make_ground_truth(scene);
  const TransmitterTruth& tt = g.transmitters[0];
  EXPECT_EQ(tt.bits, estimator::encode_text(tt.text, tt.framing));
  int seen = 0;
  for (const TruthSample& x : g.samples) {
    if (x.bit_index < 0) continue;
    ++seen;
    ASSERT_EQ(x.char_index, x.bit_index / tt.bits_per_char);
    ASSERT_EQ(x.on, tt.bits[static_cast<std::size_t>(x.bit_index)] != 0);
  }
  EXPECT_GT(seen, 100);
}

TEST(GroundTruth, TruthCentreIsTheRenderedCentroid) {
  const Scene scene(disk());
  render::AnalyticRenderer analytic;
  render::OsMesaRenderer::Config cfg;
  cfg.max_aperture_samples = 16;
  render::OsMesaRenderer osmesa(cfg);
  for (const double t : {0.0, 7'777.7, 21'000.5}) {
    const TruthSample x = truth_sample(scene, 0, t, false);
    const render::PixelRect r{static_cast<int>(x.centre_px.x()) - 12, static_cast<int>(x.centre_px.y()) - 12, 24, 24};
    for (render::Renderer* rr : {static_cast<render::Renderer*>(&analytic), static_cast<render::Renderer*>(&osmesa)}) {
      std::vector<float> out(r.area());
      rr->render_footprint(scene.instant(t), 0, r, out);
      double sum = 0.0;
      Eigen::Vector2d m = Eigen::Vector2d::Zero();
      for (int j = 0; j < r.height; ++j) {
        for (int i = 0; i < r.width; ++i) {
          const double w = out[static_cast<std::size_t>(j * r.width + i)];
          sum += w;
          m += w * Eigen::Vector2d(r.x + i, r.y + j);
        }
      }
      m /= sum;
      EXPECT_NEAR(m.x(), x.centre_px.x(), 0.05) << rr->name() << " t=" << t;
      EXPECT_NEAR(m.y(), x.centre_px.y(), 0.05) << rr->name() << " t=" << t;
      EXPECT_NEAR(sum, x.flux_lux_px2, 0.01 * sum) << rr->name();
    }
    // The disk moves at its configured image speed.
    EXPECT_NEAR(x.velocity_px_s.norm(), 3000.0, 3.0);
  }
}

TEST(GroundTruth, WritesCsvAndJson) {
  const Scene scene(disk(5'000.0));
  const GroundTruth g = make_ground_truth(scene);
  const fs::path dir = evlink::testing::temp_dir("truth");
  write_ground_truth(g, dir);
  std::ifstream csv(dir / "truth.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("t_us,tx,x_px,y_px", 0), 0u);
  std::size_t rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, g.samples.size());
  std::stringstream js;
  js << std::ifstream(dir / "truth.json").rdbuf();
  EXPECT_NE(js.str().find("\"framing\": \"uart_7e2_msb\""), std::string::npos);
  EXPECT_NE(js.str().find("Earendel"), std::string::npos);
  std::string bits;
  for (const std::uint8_t b : g.transmitters[0].bits) bits += b ? '1' : '0';
  EXPECT_NE(js.str().find(bits), std::string::npos);
}

}  // namespace
}  // namespace evlink::sim
