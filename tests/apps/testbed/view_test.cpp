#include "evlink/testbed/view.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "evlink/core/error.hpp"
#include "evlink/sim/scenario_loader.hpp"
#include "evlink/sim/scene.hpp"
#include "testing/shared_data.hpp"

namespace evlink::testbed {
namespace {

bool is(const Image& img, int x, int y, const std::array<std::uint8_t, 3>& c) {
  const std::uint8_t* p = img.at(x, y);
  return p[0] == c[0] && p[1] == c[1] && p[2] == c[2];
}

std::pair<int, int> px(const ViewStyle& s, const ViewFrame& f, double x, double y) {
  const auto [u, v] = view_pixel(s, f, x, y);
  return {static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v))};
}

// A synthetic packet: a blob of ON events at the LED, one OFF event elsewhere.
ViewFrame synthetic_frame(std::vector<Event>& storage) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 2.0);
  for (int i = 0; i < 200; ++i) {
    storage.push_back(make_event(1000 + i, static_cast<std::uint16_t>(std::lround(100 + n(rng))),
                                 static_cast<std::uint16_t>(std::lround(80 + n(rng))), 1));
  }
  storage.push_back(make_event(1300, 50, 200, 1));
  storage.push_back(make_event(1400, 300, 150, 0));
  ViewFrame f;
  f.sensor_width = 320;
  f.sensor_height = 240;
  f.t_begin = 1000;
  f.t_end = 5000;
  f.events = storage;
  f.truth = {100.0, 80.0, 5.0, 4.0, 0.3, true};
  f.truth_lit = true;
  f.estimate = {140.0, 110.0, 6.0, 5.0, 0.0, true};
  f.roi = {140.0, 110.0, 30.0, 30.0, 0.0, true};
  f.tracker = "gaukf";
  f.state = "tracking";
  f.text = "hello";
  f.strip_begin = 0;
  f.strip_end = 5000;
  f.true_bits = {{0.0, 5000.0, 1}};
  f.decoded_bits = {{1000.0, 2000.0, 1}, {2000.0, 3000.0, 0}};  // the second disagrees
  return f;
}

TEST(ViewFrame, DrawsEventsTruthAndEstimateWhereTheyAre) {
  std::vector<Event> ev;
  const ViewFrame f = synthetic_frame(ev);
  ViewStyle style;
  style.scale = 2.0;
  const Image img = render_view_frame(f, style);
  const auto [w, h] = view_frame_size(style, 320, 240);
  ASSERT_EQ(img.width, w);
  ASSERT_EQ(img.height, h);
  EXPECT_EQ(w, 640);
  EXPECT_EQ(h, 480 + style.strip_height_px);

  const auto [tx, ty] = px(style, f, 100, 80);
  EXPECT_TRUE(is(img, tx, ty, ViewColours::kTruth));
  const auto [ex, ey] = px(style, f, 140, 110);
  EXPECT_TRUE(is(img, ex, ey, ViewColours::kEstimate));
  // Lone events away from the overlays keep their polarity colours (2 × 2 output px each).
  EXPECT_TRUE(is(img, 100, 400, ViewColours::kOn));
  EXPECT_TRUE(is(img, 101, 401, ViewColours::kOn));
  EXPECT_TRUE(is(img, 600, 300, ViewColours::kOff));
  EXPECT_TRUE(is(img, 400, 420, ViewColours::kBackground));
  // The estimate's outline passes through centre + semi-major along theta = 0.
  const auto [ox, oy] = px(style, f, 146, 110);
  bool red_near = false;
  for (int d = -2; d <= 2; ++d) red_near = red_near || is(img, ox + d, oy, ViewColours::kEstimate);
  EXPECT_TRUE(red_near);

  // The strip shows the disagreeing decoded bit in red.
  std::size_t red = 0;
  for (int y = 480; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) red += is(img, x, y, {40, 40, 255}) ? 1 : 0;
  }
  EXPECT_GT(red, 10U);
}

TEST(ViewFrame, CropFollowsTheLedAndStaysOnTheSensor) {
  std::vector<Event> ev;
  ViewFrame f = synthetic_frame(ev);
  f.truth.x = 300;
  f.truth.y = 230;
  ViewStyle style;
  style.crop_px = 64;
  style.scale = 4.0;
  const Image img = render_view_frame(f, style);
  EXPECT_EQ(img.width, 256);
  EXPECT_EQ(img.height, 256 + style.strip_height_px);
  // Clamped to the bottom-right corner: sensor (256, 176) is the top-left output pixel.
  const auto [tx, ty] = px(style, f, 300, 230);
  EXPECT_EQ(tx, static_cast<int>(std::lround((300 - 256 + 0.5) * 4)));
  EXPECT_EQ(ty, static_cast<int>(std::lround((230 - 176 + 0.5) * 4)));
  EXPECT_TRUE(is(img, tx, ty, ViewColours::kTruth));
}

TEST(ViewFrame, StyleIsValidated) {
  std::vector<Event> ev;
  const ViewFrame f = synthetic_frame(ev);
  ViewStyle bad;
  bad.scale = 0.0;
  EXPECT_THROW((void)render_view_frame(f, bad), ConfigError);
  bad.scale = 1.0;
  bad.crop_px = 4;
  EXPECT_THROW((void)render_view_frame(f, bad), ConfigError);
}

// A tiny sensor and a short run keep the simulation fast.
const char* kScenario = R"(
schema: 1
name: view_test
duration_us: 16000
seed: 5
camera:
  width_px: 320
  height_px: 240
  f_number: 4
  focus_distance_m: 2
transmitters:
  - name: t
    led: bright
    bit_rate_hz: 10000
    framing: uart_8n1_lsb
    message: "ok"
    repeats: 0
    lead_in_us: 2000
    motion:
      type: linear
      start_px: [140, 120]
      velocity_px_s: [800, 0]
      range_m: 2
background:
  illuminance_lux: 500
render:
  renderer: analytic
)";

sim::Scenario tiny_scenario() { return sim::ScenarioDocument::from_string(kScenario).load(); }

TEST(RenderView, FramesShowTheLedWhereTheTruthSays) {
  const sim::Scenario scenario = tiny_scenario();
  const sim::Scene scene(scenario);
  ViewOptions opt;
  opt.from_us = 2000;
  opt.to_us = 14000;
  std::size_t frames = 0, with_led_events = 0;
  TimeUs last_end = 0;
  const ViewSummary s = render_view(scenario, opt, [&](const ViewFrame& f, const Image& img) {
    ++frames;
    EXPECT_GT(f.t_end, last_end);
    last_end = f.t_end;
    EXPECT_GT(f.t_end, opt.from_us);
    EXPECT_LT(f.t_begin, opt.to_us);
    const Eigen::Vector2d truth = scene.transmitter(0).position_px(static_cast<double>(f.t_end));
    EXPECT_NEAR(f.truth.x, truth.x(), 1e-9);
    EXPECT_NEAR(f.truth.y, truth.y(), 1e-9);
    const auto [u, v] = px(opt.style, f, truth.x(), truth.y());
    EXPECT_TRUE(is(img, u, v, ViewColours::kTruth)) << "t_end " << f.t_end;
    // The blinking LED makes events near its true position (it moves ≤ 4 px per packet).
    std::size_t near = 0;
    for (const Event& e : f.events) near += std::hypot(e.x - truth.x(), e.y - truth.y()) < 12.0 ? 1 : 0;
    with_led_events += near > 0 ? 1 : 0;
    EXPECT_EQ(f.events.size(), f.events_in);
  });
  EXPECT_EQ(s.frames, frames);
  // 12 ms of 4 ms packets, aligned to the first event: three or four packets overlap.
  EXPECT_GE(frames, 3U);
  EXPECT_LE(frames, 4U);
  EXPECT_EQ(with_led_events, frames);
  EXPECT_EQ(s.sent, "ok");
}

// The paper's disk, shortened: the receiver locks within a few packets, so the strip's recovered
// bits can be checked against the sent line level at their centres (a time offset or an inverted
// level in either row would fail this).
TEST(RenderView, RecoveredBitsLineUpWithTheSentBits) {
  const std::vector<std::string> set{"duration_us=60000"};
  const sim::Scenario scenario = sim::load_scenario(EVLINK_SOURCE_DIR "/scenarios/paper/disk.yaml", set);
  ViewOptions opt;
  opt.from_us = 30000;
  std::size_t bits = 0, agree = 0, tracking = 0;
  const ViewSummary s = render_view(scenario, opt, [&](const ViewFrame& f, const Image&) {
    tracking += f.state == "tracking" ? 1 : 0;
    for (const ViewBit& d : f.decoded_bits) {
      const double mid = 0.5 * (d.t0_us + d.t1_us);
      EXPECT_LE(d.t1_us, static_cast<double>(f.t_end) + 1e-6);  // nothing from the future
      for (const ViewBit& t : f.true_bits) {
        if (mid >= t.t0_us && mid < t.t1_us) {
          ++bits;
          agree += t.value == d.value ? 1 : 0;
        }
      }
    }
  });
  EXPECT_GE(s.frames, 7U);
  EXPECT_GE(tracking, s.frames - 1);
  ASSERT_GT(bits, 200U);
  EXPECT_GT(static_cast<double>(agree) / static_cast<double>(bits), 0.9);
}

TEST(WriteView, DirectoryGetsOnePngPerPacket) {
  const auto dir = evlink::testing::temp_dir("view");
  { std::ofstream(dir / "frame_999999.png") << "stale"; }
  { std::ofstream(dir / "notes.txt") << "keep"; }
  ViewOptions opt;
  opt.style.crop_px = 96;
  opt.style.scale = 3.0;
  const ViewSummary s = write_view(tiny_scenario(), opt, dir);
  std::size_t pngs = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() == ".png") {
      ++pngs;
      const Image img = read_image(e.path());
      EXPECT_EQ(img.width, s.width);
      EXPECT_EQ(img.height, s.height);
    }
  }
  EXPECT_EQ(s.width, 288);
  EXPECT_GE(s.frames, 4U);  // 16 ms of 4 ms packets
  EXPECT_EQ(pngs, s.frames);
  EXPECT_TRUE(std::filesystem::exists(dir / "frame_000000.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "frame_999999.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "notes.txt"));
  std::filesystem::remove_all(dir);
}

TEST(WriteView, VideoIsWrittenOrRefusedWithAReason) {
  const auto dir = evlink::testing::temp_dir("view_mp4");
  ViewOptions opt;
  opt.to_us = 8000;
  try {
    const ViewSummary s = write_view(tiny_scenario(), opt, dir / "run.mp4");
    EXPECT_GT(s.frames, 0U);
    EXPECT_GT(std::filesystem::file_size(dir / "run.mp4"), 0U);
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("mp4v"), std::string::npos) << e.what();
    EXPECT_FALSE(std::filesystem::exists(dir / "run.mp4"));
  }
  // No temporary left behind either way.
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.path().filename() == "run.mp4" ? 0 : 1;
  EXPECT_EQ(files, 0U);
  std::filesystem::remove_all(dir);
}

TEST(RenderView, OptionsAreValidated) {
  ViewOptions opt;
  opt.from_us = 5000;
  opt.to_us = 4000;
  EXPECT_THROW((void)render_view(tiny_scenario(), opt, [](const ViewFrame&, const Image&) {}), ConfigError);
  opt.to_us = -1;
  opt.from_us = 1'000'000;  // past the end of the run
  EXPECT_THROW((void)render_view(tiny_scenario(), opt, [](const ViewFrame&, const Image&) {}), ConfigError);
}

}  // namespace
}  // namespace evlink::testbed
