// Acquisition: finds a blinking blob among noise and a moving bar over 200 seeded placements,
// rejects bars, hot pixels and pure noise, reports several transmitters best first, forgets a
// transmitter that stopped, and keeps its window bounded.
#include "evlink/estimator/acquisition.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <algorithm>
#include <optional>
#include <string>
#include <random>
#include <vector>

#include "evlink/core/error.hpp"
#include "led_trail_generator.hpp"
#include "testing/blink_generator.hpp"

namespace evlink::estimator {
namespace {

using testing::LabelledStream;

constexpr TimeUs kPacketUs = 4'000;

/// Feeds [t0, t1) of a sorted stream in 4 ms packets, calling detect() after each as the pipeline
/// does; returns the last result. `on_packet` sees every intermediate result.
template <typename OnPacket>
std::optional<Detection> run(Acquisition& acq, const LabelledStream& s, TimeUs t0, TimeUs t1, OnPacket on_packet) {
  std::optional<Detection> last;
  const auto bounds = testing::packet_bounds(s.events, t0, t1, kPacketUs);
  for (std::size_t p = 0; p + 1 < bounds.size(); ++p) {
    acq.accept(EventSpan(s.events.data() + bounds[p], bounds[p + 1] - bounds[p]));
    last = acq.detect();
    on_packet(last);
  }
  return last;
}

std::optional<Detection> run(Acquisition& acq, const LabelledStream& s, TimeUs t0, TimeUs t1) {
  return run(acq, s, t0, t1, [](const std::optional<Detection>&) {});
}

TEST(Acquisition, ConfigErrorsNameTheField) {
  const auto field_of = [](Acquisition::Config c) -> std::string {
    try {
      Acquisition a(c);
    } catch (const ConfigError& e) {
      return e.field();
    }
    return "";
  };
  Acquisition::Config c;
  c.geometry = {64, 48};  // small, so the many constructions stay cheap
  EXPECT_EQ(field_of(c), "");
  Acquisition::Config bad = c;
  bad.window_us = 0;
  EXPECT_EQ(field_of(bad), "window_us");
  bad = c;
  bad.max_flip_gap_us = c.window_us + 1;
  EXPECT_EQ(field_of(bad), "max_flip_gap_us");
  bad = c;
  bad.min_flip_interval_us = -1;
  EXPECT_EQ(field_of(bad), "min_flip_interval_us");
  bad = c;
  bad.min_flips_per_pixel = 1;
  EXPECT_EQ(field_of(bad), "min_flips_per_pixel");
  bad = c;
  bad.min_flickering_neighbours = 9;
  EXPECT_EQ(field_of(bad), "min_flickering_neighbours");
  bad = c;
  bad.min_fill = 1.5;
  EXPECT_EQ(field_of(bad), "min_fill");
  bad = c;
  bad.min_pixels = 0;
  EXPECT_EQ(field_of(bad), "min_pixels");
  bad = c;
  bad.min_score = -1;
  EXPECT_EQ(field_of(bad), "min_score");
  bad = c;
  bad.max_window_events = 0;
  EXPECT_EQ(field_of(bad), "max_window_events");
  bad = c;
  bad.max_candidates = 0;
  EXPECT_EQ(field_of(bad), "max_candidates");
  bad = c;
  bad.cell_px = 0;
  EXPECT_EQ(field_of(bad), "cell_px");
  bad = c;
  bad.geometry = {};
  EXPECT_EQ(field_of(bad), "geometry");
}

TEST(Acquisition, FindsBlinkingBlobAmongNoiseAndMovingBarIn200Placements) {
  // GIVEN 200 seeded scenes: a blinking blob (radius 2–6 px, 1–10 kHz, up to 300 px/s) anywhere on
  // the sensor, a bright bar sweeping across at 500–3000 px/s, and 30k ev/s noise, 40 ms each
  constexpr int kTrials = 200;
  constexpr TimeUs kDuration = 40'000;
  std::mt19937_64 rng(20'240'601);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  Acquisition acq({});
  int found = 0;
  int false_positives = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    testing::BlinkingBlob blob;
    blob.radius_px = 2.0 + 4.0 * u01(rng);
    blob.blink_hz = std::exp(std::log(1000.0) + u01(rng) * std::log(10.0));
    blob.phase = u01(rng);
    const double speed = 300.0 * u01(rng);
    const double heading = 2.0 * std::numbers::pi * u01(rng);
    blob.vx_px_per_s = speed * std::cos(heading);
    blob.vy_px_per_s = speed * std::sin(heading);
    const double margin = blob.radius_px + 15.0;  // keep the whole path on the sensor
    blob.x0_px = margin + (1280.0 - 2 * margin) * u01(rng);
    blob.y0_px = margin + (720.0 - 2 * margin) * u01(rng);
    testing::MovingBar bar;
    bar.width_px = 6.0 + 14.0 * u01(rng);
    bar.vx_px_per_s = (u01(rng) < 0.5 ? -1.0 : 1.0) * (500.0 + 2500.0 * u01(rng));
    bar.x0_px = 100.0 + 1080.0 * u01(rng);
    bar.y0_px = static_cast<int>(600.0 * u01(rng));
    bar.y1_px = bar.y0_px + 60 + static_cast<int>(240.0 * u01(rng));
    LabelledStream s;
    testing::add_blinking_blob(s, blob, kEvk4Geometry, 0, kDuration, rng());
    testing::add_moving_bar(s, bar, kEvk4Geometry, 0, kDuration, rng());
    testing::add_uniform_noise(s, kEvk4Geometry, 30'000, 0, kDuration, rng());
    s.sort_by_time();

    // WHEN acquisition runs from scratch over the scene
    acq.reset();
    const std::optional<Detection> d = run(acq, s, 0, kDuration);

    // THEN the best candidate is the blob: within 3 px of where it is at the end of the scene
    const double ex = blob.x_at(kDuration, 0);
    const double ey = blob.y_at(kDuration, 0);
    if (d && std::hypot(d->x - ex, d->y - ey) <= 3.0) ++found;
    for (const Detection& c : acq.candidates()) {
      if (std::hypot(c.x - ex, c.y - ey) > 3.0 + blob.radius_px) ++false_positives;
    }
  }
  std::printf("[ measured ] blob found in %d/%d placements, %d false candidates\n", found, kTrials, false_positives);
  RecordProperty("found", found);
  EXPECT_GE(found, kTrials * 95 / 100);
  EXPECT_LE(false_positives, kTrials * 5 / 100);
}

TEST(Acquisition, FindsAFastMovingBlob) {
  // GIVEN a blob moving at 1000 px/s (30 px per window) in a random direction, 50 seeds
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  Acquisition acq({});
  int found = 0;
  for (int trial = 0; trial < 50; ++trial) {
    testing::BlinkingBlob blob;
    blob.radius_px = 2.0 + 4.0 * u01(rng);
    blob.blink_hz = std::exp(std::log(1000.0) + u01(rng) * std::log(10.0));
    const double heading = 2.0 * std::numbers::pi * u01(rng);
    blob.vx_px_per_s = 1000.0 * std::cos(heading);
    blob.vy_px_per_s = 1000.0 * std::sin(heading);
    blob.x0_px = 640;
    blob.y0_px = 360;
    LabelledStream s;
    testing::add_blinking_blob(s, blob, kEvk4Geometry, 0, 40'000, rng());
    testing::add_uniform_noise(s, kEvk4Geometry, 30'000, 0, 40'000, rng());
    s.sort_by_time();
    acq.reset();
    const auto d = run(acq, s, 0, 40'000);
    // THEN it is found where the blob is now (not at the middle of its path over the window, 15 px
    // behind), moving along its heading at about its speed
    if (!d) continue;
    const double err = std::hypot(d->x - blob.x_at(40'000, 0), d->y - blob.y_at(40'000, 0));
    const double along = d->vx * std::cos(heading) + d->vy * std::sin(heading);
    if (err <= 4.0 && along > 500.0 && along < 1500.0) {
      ++found;
    } else {
      std::printf("  trial %d: error %.1f px, speed along the heading %.0f px/s\n", trial, err, along);
    }
  }
  std::printf("[ measured ] blob moving at 1000 px/s found in %d/50 scenes\n", found);
  EXPECT_GE(found, 45);
}

TEST(Acquisition, FindsATinyFaintLedWithinAFewWindows) {
  // GIVEN the paper's operating point: a 4-pixel LED firing on 20 % of its transitions (~1.6k ev/s)
  // in 28k ev/s of noise, 50 seeds
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  Acquisition acq({});
  int found = 0;
  for (int trial = 0; trial < 50; ++trial) {
    testing::BlinkingBlob blob;
    blob.radius_px = 1.2;
    blob.p_fire = 0.2;
    blob.max_events_per_edge = 1;
    blob.blink_hz = 1000.0 + 9000.0 * u01(rng);
    blob.x0_px = 100.5 + std::floor(1000.0 * u01(rng));
    blob.y0_px = 100.5 + std::floor(500.0 * u01(rng));
    LabelledStream s;
    testing::add_blinking_blob(s, blob, kEvk4Geometry, 0, 100'000, rng());
    testing::add_uniform_noise(s, kEvk4Geometry, 28'000, 0, 100'000, rng());
    s.sort_by_time();
    acq.reset();
    // WHEN acquisition runs for 100 ms, THEN some packet yields the LED, and nothing else ever
    bool hit = false;
    bool wrong = false;
    run(acq, s, 0, 100'000, [&](const std::optional<Detection>& d) {
      if (!d) return;
      (std::hypot(d->x - blob.x0_px, d->y - blob.y0_px) <= 1.0 ? hit : wrong) = true;
    });
    found += hit && !wrong ? 1 : 0;
  }
  std::printf("[ measured ] tiny faint LED found within 100 ms in %d/50 scenes\n", found);
  EXPECT_GE(found, 45);
}

TEST(Acquisition, RejectsMovingBarsWithoutBlob) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  Acquisition acq({});
  for (int trial = 0; trial < 20; ++trial) {
    LabelledStream s;
    for (int k = 0; k < 3; ++k) {
      testing::MovingBar bar;
      bar.width_px = 2.0 + 18.0 * u01(rng);  // thin bars give ON and OFF close together
      bar.vx_px_per_s = (u01(rng) < 0.5 ? -1.0 : 1.0) * (300.0 + 5000.0 * u01(rng));
      bar.x0_px = 1280.0 * u01(rng);
      bar.y0_px = static_cast<int>(500.0 * u01(rng));
      bar.y1_px = bar.y0_px + 150;
      bar.p_wrong_polarity = 0.05;
      testing::add_moving_bar(s, bar, kEvk4Geometry, 0, 60'000, rng());
    }
    testing::add_uniform_noise(s, kEvk4Geometry, 30'000, 0, 60'000, rng());
    s.sort_by_time();
    acq.reset();
    int detections = 0;
    run(acq, s, 0, 60'000, [&](const std::optional<Detection>& d) { detections += d ? 1 : 0; });
    EXPECT_EQ(detections, 0) << "trial " << trial;
  }
}

TEST(Acquisition, RejectsHotPixels) {
  // GIVEN hot pixels that flicker fast, including on the border, in noise
  LabelledStream s;
  testing::add_hot_pixel(s, 500, 400, 5'000, 0.9, 0, 100'000, 1);
  testing::add_hot_pixel(s, 0, 0, 2'000, 1.0, 0, 100'000, 2);
  testing::add_hot_pixel(s, 1279, 719, 8'000, 0.5, 0, 100'000, 3);
  testing::add_uniform_noise(s, kEvk4Geometry, 30'000, 0, 100'000, 4);
  s.sort_by_time();
  Acquisition acq({});
  // WHEN acquisition runs, THEN nothing is ever detected and the hot pixels are seen as isolated
  int detections = 0;
  run(acq, s, 0, 100'000, [&](const std::optional<Detection>& d) { detections += d ? 1 : 0; });
  EXPECT_EQ(detections, 0);
  EXPECT_EQ(acq.isolated_pixels(), 3u);
  EXPECT_GE(acq.cells_considered(), 3u);

  // GIVEN the same hot pixels plus a blob, one of them inside the blob
  testing::BlinkingBlob blob;
  blob.x0_px = 500;
  blob.y0_px = 400;
  blob.radius_px = 4;
  testing::add_blinking_blob(s, blob, kEvk4Geometry, 0, 100'000, 5);
  s.sort_by_time();
  acq.reset();
  const std::optional<Detection> d = run(acq, s, 0, 100'000);
  // THEN the blob is the only candidate, and the hot pixel does not pull its centroid
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(acq.candidates().size(), 1u);
  EXPECT_NEAR(d->x, 500.0, 0.5);
  EXPECT_NEAR(d->y, 400.0, 0.5);
}

TEST(Acquisition, NothingOnPureNoise) {
  Acquisition acq({});
  for (const double rate : {30'000.0, 300'000.0}) {
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      LabelledStream s;
      testing::add_uniform_noise(s, kEvk4Geometry, rate, 0, 200'000, seed);
      s.sort_by_time();
      acq.reset();
      int detections = 0;
      run(acq, s, 0, 200'000, [&](const std::optional<Detection>& d) { detections += d ? 1 : 0; });
      EXPECT_EQ(detections, 0) << rate << " ev/s, seed " << seed;
      EXPECT_TRUE(acq.candidates().empty());
    }
  }
}

TEST(Acquisition, ReportsSeveralTransmittersBestFirst) {
  testing::BlinkingBlob big;
  big.x0_px = 300;
  big.y0_px = 300;
  big.radius_px = 6;
  testing::BlinkingBlob small = big;
  small.x0_px = 900;
  small.y0_px = 200;
  small.radius_px = 3;
  small.blink_hz = 7'000;
  LabelledStream s;
  testing::add_blinking_blob(s, big, kEvk4Geometry, 0, 40'000, 1);
  testing::add_blinking_blob(s, small, kEvk4Geometry, 0, 40'000, 2);
  testing::add_uniform_noise(s, kEvk4Geometry, 30'000, 0, 40'000, 3);
  s.sort_by_time();
  Acquisition acq({});
  const auto d = run(acq, s, 0, 40'000);
  ASSERT_TRUE(d.has_value());
  ASSERT_EQ(acq.candidates().size(), 2u);
  const Detection& first = acq.candidates()[0];
  const Detection& second = acq.candidates()[1];
  EXPECT_GE(first.score, second.score);
  EXPECT_NEAR(first.x, 300, 1.0);
  EXPECT_NEAR(first.y, 300, 1.0);
  EXPECT_NEAR(second.x, 900, 1.0);
  EXPECT_NEAR(second.y, 200, 1.0);
  // A balanced blinker: ON/OFF near 1, score near its pixel count.
  EXPECT_NEAR(first.on_off_ratio, 1.0, 0.2);
  EXPECT_GT(first.score, 0.8 * first.pixels);
  EXPECT_GE(acq.components_considered(), 2u);
}

TEST(Acquisition, RadiusFollowsTheBlobSize) {
  for (const double r : {2.5, 4.0, 8.0, 12.0}) {
    testing::BlinkingBlob blob;
    blob.x0_px = 640.3;
    blob.y0_px = 360.7;
    blob.radius_px = r;
    LabelledStream s;
    testing::add_blinking_blob(s, blob, kEvk4Geometry, 0, 40'000, 7);
    testing::add_uniform_noise(s, kEvk4Geometry, 30'000, 0, 40'000, 8);
    s.sort_by_time();
    Acquisition acq({});
    const auto d = run(acq, s, 0, 40'000);
    ASSERT_TRUE(d.has_value()) << r;
    EXPECT_NEAR(d->radius_px, r, 0.2 * r + 0.5) << r;
    EXPECT_NEAR(d->x, blob.x0_px, 0.5);
    EXPECT_NEAR(d->y, blob.y0_px, 0.5);
  }
}

TEST(Acquisition, FindsAClippedBlobInTheCorner) {
  testing::BlinkingBlob blob;
  blob.x0_px = 1.0;
  blob.y0_px = 718.0;
  blob.radius_px = 5;
  LabelledStream s;
  testing::add_blinking_blob(s, blob, kEvk4Geometry, 0, 40'000, 1);
  s.sort_by_time();
  Acquisition acq({});
  const auto d = run(acq, s, 0, 40'000);
  ASSERT_TRUE(d.has_value());
  EXPECT_LT(std::hypot(d->x - 1.0, d->y - 718.0), 3.0);  // biased inward by the clipping only
}

TEST(Acquisition, ForgetsATransmitterThatStopped) {
  // GIVEN a blob for 40 ms, then noise only
  testing::BlinkingBlob blob;
  LabelledStream s;
  testing::add_blinking_blob(s, blob, kEvk4Geometry, 0, 40'000, 1);
  testing::add_uniform_noise(s, kEvk4Geometry, 30'000, 0, 120'000, 2);
  s.sort_by_time();
  Acquisition acq({});
  EXPECT_TRUE(run(acq, s, 0, 40'000).has_value());
  // WHEN more than a window of noise follows, THEN nothing is detected any more
  EXPECT_FALSE(run(acq, s, 40'000, 40'000 + acq.config().window_us + kPacketUs).has_value());
  EXPECT_EQ(acq.cells_considered(), 0u);
  EXPECT_LE(acq.window_span_us(), acq.config().window_us);
}

TEST(Acquisition, ResetAllowsTimeToRestart) {
  testing::BlinkingBlob blob;
  LabelledStream s;
  testing::add_blinking_blob(s, blob, kEvk4Geometry, 0, 40'000, 1);
  s.sort_by_time();
  Acquisition acq({});
  ASSERT_TRUE(run(acq, s, 0, 40'000).has_value());
  EXPECT_THROW(acq.accept(EventSpan(s.events.data(), 1)), std::out_of_range);  // back in time
  acq.reset();
  EXPECT_EQ(acq.window_events(), 0u);
  EXPECT_FALSE(acq.detect().has_value());
  ASSERT_TRUE(run(acq, s, 0, 40'000).has_value());  // same events again, from t = 0
}

TEST(Acquisition, RejectsUnsortedPacket) {
  Acquisition acq({});
  const std::vector<Event> events{make_event(10, 1, 1, 1), make_event(5, 1, 1, 0)};
  EXPECT_THROW(acq.accept(events), std::out_of_range);
}

TEST(Acquisition, WindowIsBoundedAndOverflowCounted) {
  testing::BlinkingBlob blob;
  blob.radius_px = 8;
  blob.blink_hz = 10'000;
  LabelledStream s;
  testing::add_blinking_blob(s, blob, kEvk4Geometry, 0, 40'000, 1);
  s.sort_by_time();
  // About 5.4M ev/s: 20'000 events are under 4 ms, a seventh of the configured window.
  Acquisition::Config c;
  c.max_window_events = 20'000;
  Acquisition acq(c);
  const auto d =
      run(acq, s, 0, 40'000, [&](const std::optional<Detection>&) { EXPECT_LE(acq.window_events(), 20'000u); });
  EXPECT_GT(acq.stats().window_overflow, 0u);
  EXPECT_TRUE(d.has_value());  // a shorter effective window still sees the blinking
}

TEST(Acquisition, IgnoresOutOfBoundsEvents) {
  Acquisition acq({});
  std::vector<Event> events;
  for (int i = 0; i < 100; ++i) events.push_back(make_event(i, 1280, static_cast<std::uint16_t>(i), i % 2));
  acq.accept(events);
  EXPECT_EQ(acq.stats().out_of_bounds, 100u);
  EXPECT_EQ(acq.window_events(), 0u);
  EXPECT_FALSE(acq.detect().has_value());
}

}  // namespace
}  // namespace evlink::estimator

// ---- dense-burst fallback: LEDs whose pixels do not flicker one by one ----

namespace evlink::estimator {
namespace {

TEST(Acquisition, FindsAFastLedWhosePixelsDoNotFlickerWithinFivePackets) {
  // 1 kHz while moving at 10 000 px/s (and slower/faster combinations): a pixel sees the LED for
  // a fraction of one bit, so only the pooled bursts can show the blinking.
  int found = 0, trials = 0;
  double worst_error = 0.0;
  for (const double bit_rate : {1000.0, 5000.0, 10000.0}) {
    for (const double speed : {1500.0, 10000.0}) {
      for (std::uint64_t seed = 1; seed <= 3; ++seed) {
        testing_led::LedTrailSpec spec;
        spec.seed = seed * 101 + static_cast<std::uint64_t>(speed + bit_rate);
        spec.speed_px_s = speed;
        spec.bit_rate_hz = bit_rate;
        spec.phase_rad = 0.7 * static_cast<double>(seed);
        spec.bits = testing_led::message_bits("Shall I compare thee", 1, 2);
        const std::vector<Event> ev = testing_led::generate_led_trail(spec);
        Acquisition acq({});
        std::optional<Detection> det;
        TimeUs t_det = 0;
        std::size_t i = 0;
        for (TimeUs end = kPacketUs; end <= 5 * kPacketUs && !det; end += kPacketUs) {
          const std::size_t j = static_cast<std::size_t>(
              std::lower_bound(ev.begin(), ev.end(), end, [](const Event& e, TimeUs t) { return e.t < t; }) -
              ev.begin());
          acq.accept(EventSpan(ev.data() + i, j - i));
          i = j;
          det = acq.detect();
          t_det = end;
        }
        ++trials;
        if (!det) continue;
        double x = 0, y = 0;
        testing_led::led_position(spec, static_cast<double>(t_det), x, y);
        const double err = std::hypot(det->x - x, det->y - y);
        worst_error = std::max(worst_error, err);
        // Within the tracker's initial gate (the flicker path, which may answer first at low speed
        // because the OFF trail crosses the ON pixels, has its centroid pulled along the trail).
        EXPECT_LT(err, 10.0) << "f " << bit_rate << " v " << speed << " seed " << seed;
        if (!det->dense) {
          ++found;
          continue;
        }
        // The velocity estimate points along the motion (it seeds the tracker).
        double xa = 0, ya = 0;
        testing_led::led_position(spec, static_cast<double>(t_det) - 1000.0, xa, ya);
        const double along = (det->vx * (x - xa) + det->vy * (y - ya)) / std::hypot(x - xa, y - ya);
        EXPECT_GT(along, 0.5 * speed) << "f " << bit_rate << " v " << speed << " seed " << seed;
        ++found;
      }
    }
  }
  std::printf("[ measured ] emulator-like LED found within 5 packets in %d/%d streams, worst error %.2f px\n", found,
              trials, worst_error);
  EXPECT_GE(found, trials - 2);
}

TEST(Acquisition, DenseFallbackRejectsASteadyDenseStream) {
  // The same spot, lit all the time: as dense as the LED but without bursts (dispersion ≈ 1).
  testing_led::LedTrailSpec spec;
  spec.seed = 17;
  spec.speed_px_s = 3000;
  spec.bits.assign(100, 1);  // 20 ms of steady light
  const std::vector<Event> ev = testing_led::generate_led_trail(spec);
  Acquisition acq({});
  int detections = 0;
  std::size_t i = 0;
  for (TimeUs end = kPacketUs; end <= 20'000; end += kPacketUs) {
    const std::size_t j = static_cast<std::size_t>(
        std::lower_bound(ev.begin(), ev.end(), end, [](const Event& e, TimeUs t) { return e.t < t; }) - ev.begin());
    acq.accept(EventSpan(ev.data() + i, j - i));
    i = j;
    detections += acq.detect() ? 1 : 0;
  }
  EXPECT_EQ(detections, 0);
  Acquisition::Config bad;
  bad.dense_window_us = 0;
  try {
    Acquisition a(bad);
    ADD_FAILURE() << "dense_window_us = 0 accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("dense_window_us"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace evlink::estimator
