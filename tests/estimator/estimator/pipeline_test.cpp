#include "evlink/estimator/pipeline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "evlink/core/error.hpp"
#include "evlink/estimator/framing.hpp"
#include "led_trail_generator.hpp"
#include "testing/blob_generator.hpp"

namespace evlink::estimator {
namespace {

constexpr std::string_view kText = "Shall I compare thee to a summer's day?";

testing::BlobSpec moving_blob(double speed_px_s, double bit_rate_hz, std::uint64_t seed) {
  testing::BlobSpec spec;
  spec.seed = seed;
  spec.path = testing::BlobPath::kCircle;
  spec.cx = 640;
  spec.cy = 360;
  spec.radius_px = 305;  // the paper's disk: diameter ≈ 610 px
  spec.speed_px_per_s = speed_px_s;
  spec.bit_rate_hz = bit_rate_hz;
  spec.events_per_edge = 60;
  spec.noise_rate_hz = 3000;
  // Three copies: acquisition needs some blinking before the track exists, so the first copy may
  // be partly lost (a receiver that joins mid-message); the later ones must come through.
  for (int copy = 0; copy < 3; ++copy) {
    const std::vector<std::uint8_t> one = encode_message(kText, FrameFormat::kUart7E2MsbFirst, 20, 0);
    spec.bits.insert(spec.bits.end(), one.begin(), one.end());
  }
  for (int k = 0; k < 40; ++k) spec.bits.push_back(1);
  const std::vector<int>& bits = spec.bits;
  spec.duration_us = static_cast<TimeUs>(static_cast<double>(bits.size()) * 1e6 / bit_rate_hz);
  return spec;
}

PipelineConfig config_for(double bit_rate_hz, bool threaded) {
  PipelineConfig c;
  c.decoder.bit_rate_hz = bit_rate_hz;
  c.threaded = threaded;
  return c;
}

std::string run(const PipelineConfig& c, std::span<const Event> events, std::size_t batch,
                PipelineStats* stats = nullptr) {
  Pipeline p(c);
  for (std::size_t i = 0; i < events.size(); i += batch) {
    p.accept(events.subspan(i, std::min(batch, events.size() - i)));
  }
  p.finish();
  if (stats) *stats = p.stats();
  return p.text();
}

TEST(Pipeline, DecodesAMovingBlinkingBlob) {
  // Acquisition (flicker counting per pixel) needs the blob to stay on a pixel for a few blinks:
  // reliable to ~1000 px/s (acquisition.hpp). Faster transmitters are tracked once acquired.
  for (const double speed : {300.0, 1000.0}) {
    const testing::BlobSpec spec = moving_blob(speed, 2000, 11);
    const testing::BlobStream s = testing::generate_blob_events(spec);
    PipelineStats st;
    const std::string text = run(config_for(2000, false), s.events, 4096, &st);
    EXPECT_NE(text.find(kText), std::string::npos) << "speed " << speed << " decoded '" << text << "'";
    EXPECT_GE(st.acquisitions, 1u);
    EXPECT_LT(st.events_region, st.events_in);
  }
}

TEST(Pipeline, TracksAndDecodesAnEmulatorLikeLedUpTo10000PxPerS) {
  // ON events at the LED while it is lit, OFF events trailing it, no per-pixel flicker (see
  // led_trail_generator.hpp): acquisition must use the dense-burst fallback, the tracker must
  // follow the ON events (the OFF trail lags by tens of px) and the decoder must cope with a
  // signal that is mostly ON events.
  struct Case {
    double speed, bit_rate;
  };
  for (const Case c : {Case{1000, 1000}, Case{10000, 1000}, Case{6000, 5000}, Case{10000, 10000}}) {
    testing_led::LedTrailSpec spec;
    spec.seed = static_cast<std::uint64_t>(c.speed + c.bit_rate);
    spec.speed_px_s = c.speed;
    spec.bit_rate_hz = c.bit_rate;
    spec.bits = testing_led::message_bits(kText, 2, 20);
    spec.on_rate_hz = 600'000;  // as in the emulated disk recordings
    const std::vector<Event> ev = testing_led::generate_led_trail(spec);
    Pipeline p(config_for(c.bit_rate, false));
    p.accept(ev);
    p.finish();
    double se = 0.0, worst = 0.0;
    int n = 0;
    for (const PacketRecord& r : p.packets()) {
      if (!r.tracking || !r.estimate.valid) continue;
      double x = 0, y = 0;
      testing_led::led_position(spec, static_cast<double>(r.t_end), x, y);
      const double e = std::hypot(r.estimate.x - x, r.estimate.y - y);
      se += e * e;
      worst = std::max(worst, e);
      ++n;
    }
    const double rmse = n > 0 ? std::sqrt(se / n) : 0.0;
    const std::string text = p.text();
    std::printf("[ metric ] emulator-like LED %5.0f px/s %5.0f bit/s: rmse %.2f px, max %.2f px over %d packets, "
                "%zu acquisitions, %zu chars\n",
                c.speed, c.bit_rate, rmse, worst, n, static_cast<std::size_t>(p.stats().acquisitions), text.size());
    EXPECT_GT(n, static_cast<int>(p.packets().size()) * 9 / 10) << c.speed << " px/s " << c.bit_rate << " bit/s";
    EXPECT_LT(rmse, 3.0) << c.speed << " px/s " << c.bit_rate << " bit/s";
    EXPECT_EQ(p.stats().losses, 0u) << c.speed << " px/s " << c.bit_rate << " bit/s";
    EXPECT_NE(text.find(kText), std::string::npos)
        << c.speed << " px/s " << c.bit_rate << " bit/s: decoded '" << text << "'";
    EXPECT_EQ(text.find('\x7F'), std::string::npos) << "no DEL from an idle line or the stream end";
  }
}

TEST(Pipeline, TwoThreadsGiveTheSameOutputAsOne) {
  const testing::BlobSpec spec = moving_blob(2000, 5000, 5);
  const testing::BlobStream s = testing::generate_blob_events(spec);
  PipelineConfig single = config_for(5000, false);
  PipelineConfig threaded = config_for(5000, true);
  threaded.shared_buffer_items = 64;  // small: forces the tracking side to wait for the decoder
  PipelineStats st1, st2;
  const std::string a = run(single, s.events, 1000, &st1);
  const std::string b = run(threaded, s.events, 777, &st2);
  EXPECT_EQ(a, b);
  EXPECT_EQ(st1.events_region, st2.events_region);
  EXPECT_EQ(st1.packets, st2.packets);
  EXPECT_EQ(st2.buffer_dropped, 0u);
}

TEST(Pipeline, BatchingDoesNotChangeTheResult) {
  const testing::BlobSpec spec = moving_blob(1500, 2000, 3);
  const testing::BlobStream s = testing::generate_blob_events(spec);
  EXPECT_EQ(run(config_for(2000, false), s.events, 1), run(config_for(2000, false), s.events, 100000));
}

TEST(Pipeline, EveryTrackerRunsOnTheSamePackets) {
  const testing::BlobSpec spec = moving_blob(1000, 2000, 9);
  const testing::BlobStream s = testing::generate_blob_events(spec);
  for (const TrackerKind kind : {TrackerKind::kGaUkf, TrackerKind::kEkf, TrackerKind::kUkf}) {
    PipelineConfig c = config_for(2000, false);
    c.tracker = kind;
    Pipeline p(c);
    p.accept(s.events);
    p.finish();
    EXPECT_EQ(p.tracker().name(), tracker_kind_name(kind));
    EXPECT_GT(p.stats().packets, 0u);
    for (const PacketRecord& r : p.packets()) {
      if (r.estimate.valid) {
        ASSERT_TRUE(std::isfinite(r.estimate.x) && std::isfinite(r.estimate.y)) << tracker_kind_name(kind);
      }
    }
  }
}

TEST(Pipeline, RejectsBadConfigAndOutOfOrderInput) {
  PipelineConfig c;
  c.packet_us = 10;
  EXPECT_THROW({ Pipeline p(c); }, ConfigError);
  EXPECT_THROW((void)parse_tracker_kind("kalman"), ConfigError);
  Pipeline p(PipelineConfig{});
  const std::vector<Event> a{make_event(100, 1, 1, 1)};
  const std::vector<Event> b{make_event(50, 1, 1, 1)};
  p.accept(a);
  EXPECT_THROW(p.accept(b), std::out_of_range);
}

TEST(Pipeline, EmptyAndNoiseOnlyStreamsDecodeNothing) {
  Pipeline p(PipelineConfig{});
  p.finish();
  EXPECT_TRUE(p.text().empty());
  testing::BlobSpec spec = moving_blob(0, 2000, 1);
  spec.events_per_edge = 0;  // noise only
  const testing::BlobStream s = testing::generate_blob_events(spec);
  Pipeline q(PipelineConfig{});
  q.accept(s.events);
  q.finish();
  EXPECT_EQ(q.stats().acquisitions, 0u);
  EXPECT_TRUE(q.text().empty());
}

}  // namespace
}  // namespace evlink::estimator
