#include "evlink/testbed/plot.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "evlink/core/error.hpp"
#include "testing/shared_data.hpp"

namespace evlink::testbed {
namespace {

std::size_t count_colour(const Image& img, const std::array<std::uint8_t, 3>& c) {
  std::size_t n = 0;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      const std::uint8_t* p = img.at(x, y);
      if (p[0] == c[0] && p[1] == c[1] && p[2] == c[2]) ++n;
    }
  }
  return n;
}

TEST(NiceTicks, LinearStepsAreOneTwoFive) {
  const std::vector<double> t = nice_ticks(0.0, 1.0, 5, false);
  ASSERT_EQ(t.size(), 6U);
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(t[i], 0.2 * static_cast<double>(i), 1e-12);
  const std::vector<double> u = nice_ticks(1480.0, 10100.0, 6, false);
  ASSERT_GE(u.size(), 4U);
  EXPECT_DOUBLE_EQ(u[1] - u[0], 1000.0);  // 8620 / 6 = 1437 → a step of 1 × 10^3
  EXPECT_GE(u.front(), 1480.0);
  EXPECT_LE(u.back(), 10100.0);
}

TEST(NiceTicks, LogTicksAreDecadesOverAWideRange) {
  const std::vector<double> t = nice_ticks(100.0, 100000.0, 6, true);
  EXPECT_EQ(t, (std::vector<double>{100.0, 1000.0, 10000.0, 100000.0}));
  const std::vector<double> u = nice_ticks(900.0, 11000.0, 6, true);
  EXPECT_EQ(u, (std::vector<double>{1000.0, 2000.0, 5000.0, 10000.0}));
  EXPECT_TRUE(nice_ticks(-1.0, 10.0, 6, true).empty());
}

TEST(LineChart, DrawsEverySeriesInItsColourAtTheConfiguredSize) {
  LineChart::Config cfg;
  cfg.width_px = 640;
  cfg.height_px = 400;
  cfg.title = "accuracy vs speed";
  cfg.x_label = "speed (px/s)";
  cfg.y_label = "word accuracy";
  cfg.y_min = 0.0;
  cfg.y_max = 1.0;
  LineChart chart(cfg);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.1, 0.9);
  for (int k = 0; k < 3; ++k) {
    PlotSeries s;
    s.label = "series " + std::to_string(k);
    for (int i = 0; i < 6; ++i) {
      s.x.push_back(1000.0 * (i + 1));
      s.y.push_back(u(rng));
    }
    chart.add(std::move(s));
  }
  const Image img = chart.render();
  ASSERT_EQ(img.width, 640);
  ASSERT_EQ(img.height, 400);
  ASSERT_EQ(img.bgr.size(), 640U * 400U * 3U);
  // Filled markers and the legend have exactly the palette colour at their centres.
  for (int k = 0; k < 3; ++k) EXPECT_GT(count_colour(img, LineChart::palette(k)), 50U) << "series " << k;
  EXPECT_EQ(count_colour(img, LineChart::palette(3)), 0U);
}

TEST(LineChart, EmptyChartStillRenders) {
  LineChart chart(LineChart::Config{});
  const Image img = chart.render();
  EXPECT_EQ(img.width, 800);
  EXPECT_EQ(img.height, 500);
  EXPECT_EQ(count_colour(img, LineChart::palette(0)), 0U);
}

TEST(LineChart, RejectsBadConfigAndSeries) {
  LineChart::Config bad;
  bad.width_px = 10;
  EXPECT_THROW(LineChart{bad}, ConfigError);
  LineChart chart(LineChart::Config{});
  PlotSeries s;
  s.x = {1.0, 2.0};
  s.y = {1.0};
  EXPECT_THROW(chart.add(s), ConfigError);
  LineChart::Config log_cfg;
  log_cfg.log_x = true;
  LineChart log_chart(log_cfg);
  PlotSeries z;
  z.x = {0.0, 1.0};
  z.y = {1.0, 2.0};
  EXPECT_THROW(log_chart.add(z), ConfigError);
}

TEST(LineChart, PngRoundTripsLosslessly) {
  const auto dir = evlink::testing::temp_dir("plot");
  LineChart::Config cfg;
  cfg.log_x = true;
  LineChart chart(cfg);
  chart.add(PlotSeries{"p50", {500, 1000, 5000, 20000}, {30, 35, 40, 60}, false, 0});
  chart.add(PlotSeries{"p99", {500, 1000, 5000, 20000}, {80, 90, 120, 200}, true, 0});
  const Image img = chart.render();
  const auto path = dir / "sub" / "chart.png";
  chart.write_png(path);
  const Image back = read_image(path);
  ASSERT_EQ(back.width, img.width);
  ASSERT_EQ(back.height, img.height);
  EXPECT_EQ(back.bgr, img.bgr);
  // Only the published file is left behind (no temporary name).
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir / "sub")) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1U);
  std::filesystem::remove_all(dir);
}

TEST(ImageFiles, ErrorsAreTyped) {
  const auto dir = evlink::testing::temp_dir("plot_err");
  EXPECT_THROW((void)read_image(dir / "missing.png"), IoError);
  {
    std::ofstream(dir / "junk.png") << "not a png";
  }
  EXPECT_THROW((void)read_image(dir / "junk.png"), IoError);
  // A regular file where a directory is needed: the parent cannot be created.
  EXPECT_THROW(write_file_atomically(dir / "junk.png" / "x.txt", "abc"), IoError);
  Image bad;
  bad.width = 2;
  bad.height = 2;
  EXPECT_THROW(write_png(bad, dir / "bad.png"), ConfigError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace evlink::testbed
