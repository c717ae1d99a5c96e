// GridSpatialFilter and CellGrid: cell lookup, retention of a blinking blob, rejection of uniform
// noise (measured reduction), border pixels, empty and huge packets, fixed memory, ROI restriction,
// and the event accounting identity.
#include "evlink/estimator/grid_filter.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "evlink/core/error.hpp"
#include "testing/blink_generator.hpp"
#include "testing/generators.hpp"

namespace evlink::estimator {
namespace {

using testing::LabelledStream;
using testing::Source;

constexpr TimeUs kPacketUs = 4'000;  // the paper's packet length

/// Events of each source offered and kept over a whole stream.
struct Tally {
  std::array<std::uint64_t, 4> in{};
  std::array<std::uint64_t, 4> kept{};
  [[nodiscard]] std::uint64_t in_of(Source s) const { return in[static_cast<std::size_t>(s)]; }
  [[nodiscard]] std::uint64_t kept_of(Source s) const { return kept[static_cast<std::size_t>(s)]; }
};

/// Feeds `s` to the filter in packets and attributes every retained event to its source. The output
/// is the input's subsequence of kept events, and identical events share a cell (so the same fate):
/// a greedy walk matches them exactly.
Tally run_stream(GridSpatialFilter& filter, const LabelledStream& s, TimeUs t0, TimeUs t1,
                 const RegionOfInterest* roi = nullptr) {
  Tally tally;
  const auto bounds = testing::packet_bounds(s.events, t0, t1, kPacketUs);
  for (std::size_t p = 0; p + 1 < bounds.size(); ++p) {
    const EventSpan packet(s.events.data() + bounds[p], bounds[p + 1] - bounds[p]);
    filter.accept(packet, roi);
    const EventSpan out = filter.generate();
    std::size_t j = 0;
    for (std::size_t i = 0; i < packet.size(); ++i) {
      const auto src = static_cast<std::size_t>(s.sources[bounds[p] + i]);
      ++tally.in[src];
      if (j < out.size() && out[j] == packet[i]) {
        ++tally.kept[src];
        ++j;
      }
    }
    EXPECT_EQ(j, out.size()) << "output is not an in-order subsequence of the packet";
  }
  return tally;
}

void expect_accounting(const GridFilterStats& s) {
  EXPECT_EQ(s.events_in, s.events_out + s.out_of_bounds + s.outside_roi + s.rejected + s.overflow);
}

TEST(GridSpatialFilter, ConfigErrorsNameTheField) {
  const auto field_of = [](GridSpatialFilter::Config c) -> std::string {
    try {
      GridSpatialFilter f(c);
    } catch (const ConfigError& e) {
      return e.field();
    }
    return "";
  };
  GridSpatialFilter::Config c;
  EXPECT_EQ(field_of(c), "");
  c = {};
  c.geometry = {0, 720};
  EXPECT_EQ(field_of(c), "geometry");
  c = {};
  c.cell_px = 0;
  EXPECT_EQ(field_of(c), "cell_px");
  c = {};
  c.cell_px = 1281;
  EXPECT_EQ(field_of(c), "cell_px");
  c = {};
  c.min_events_per_cell = 0;
  EXPECT_EQ(field_of(c), "min_events_per_cell");
  c = {};
  c.relative_threshold = 1.5;
  EXPECT_EQ(field_of(c), "relative_threshold");
  c = {};
  c.relative_threshold = std::nan("");
  EXPECT_EQ(field_of(c), "relative_threshold");
  c = {};
  c.neighbour_radius_cells = -1;
  EXPECT_EQ(field_of(c), "neighbour_radius_cells");
  c = {};
  c.roi_margin_px = -1.0;
  EXPECT_EQ(field_of(c), "roi_margin_px");
  c = {};
  c.output_capacity_events = 0;
  EXPECT_EQ(field_of(c), "output_capacity_events");
}

TEST(GridSpatialFilter, CellGridMapsEveryPixelToItsCellAndNeighboursStayInside) {
  for (const int cell_px : {1, 7, 16, 24, 1280}) {
    for (const int pad : {0, 1, 3}) {
      const CellGrid g(kEvk4Geometry, cell_px, pad);
      ASSERT_EQ(g.cols(), (1280 + cell_px - 1) / cell_px);
      ASSERT_EQ(g.rows(), (720 + cell_px - 1) / cell_px);
      ASSERT_EQ(g.neighbour_offsets().size(), static_cast<std::size_t>((2 * pad + 1) * (2 * pad + 1)));
      ASSERT_EQ(g.neighbour_offsets()[0], 0);
      for (int y = 0; y < 720; y += (y < 8 || y > 710) ? 1 : 13) {
        for (int x = 0; x < 1280; x += (x < 8 || x > 1270) ? 1 : 11) {
          const std::uint32_t c = g.cell_of(static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y));
          ASSERT_TRUE(g.is_real(c));
          ASSERT_EQ(g.col_of(c), x / cell_px);
          ASSERT_EQ(g.row_of(c), y / cell_px);
          ASSERT_EQ(g.cell_at(x / cell_px, y / cell_px), c);
          for (const std::int32_t off : g.neighbour_offsets()) {
            const std::int64_t n = static_cast<std::int64_t>(c) + off;
            ASSERT_GE(n, 0);
            ASSERT_LT(n, static_cast<std::int64_t>(g.cell_count()));
          }
        }
      }
    }
  }
}

TEST(GridSpatialFilter, EmptyPacketGivesNothing) {
  GridSpatialFilter f({});
  f.accept({});
  EXPECT_TRUE(f.generate().empty());
  EXPECT_TRUE(f.active_cells().empty());
  EXPECT_EQ(f.last_packet().events_in, 0u);
  EXPECT_EQ(f.last_threshold(), 0u);
  const RegionOfInterest roi{100, 100, 10};
  f.accept({}, &roi);
  EXPECT_TRUE(f.generate().empty());
  EXPECT_EQ(f.totals().packets, 2u);
}

TEST(GridSpatialFilter, KeepsTheWholeBlobAndDropsUniformNoise) {
  // GIVEN 8 seeded placements of a blinking blob (radius 2–6 px, 1–10 kHz, some moving, some
  // straddling cell borders) in 30k ev/s uniform noise, 0.5 s each in 4 ms packets
  GridSpatialFilter filter({});
  std::mt19937_64 rng(2024);
  Tally all;
  for (int trial = 0; trial < 8; ++trial) {
    testing::BlinkingBlob blob;
    blob.x0_px = std::uniform_real_distribution<double>(40, 1240)(rng);
    blob.y0_px = std::uniform_real_distribution<double>(40, 680)(rng);
    blob.vx_px_per_s = std::uniform_real_distribution<double>(-60, 60)(rng);
    blob.vy_px_per_s = std::uniform_real_distribution<double>(-60, 60)(rng);
    blob.radius_px = std::uniform_real_distribution<double>(2, 6)(rng);
    blob.blink_hz = std::exp(std::uniform_real_distribution<double>(std::log(1000.0), std::log(10000.0))(rng));
    LabelledStream s;
    testing::add_blinking_blob(s, blob, kEvk4Geometry, 0, 500'000, rng());
    testing::add_uniform_noise(s, kEvk4Geometry, 30'000, 0, 500'000, rng());
    s.sort_by_time();
    // WHEN the filter runs packet by packet with no ROI
    const Tally t = run_stream(filter, s, 0, 500'000);
    // THEN every blob event is kept and at least 95 % of the noise is removed
    EXPECT_EQ(t.kept_of(Source::kBlob), t.in_of(Source::kBlob)) << "trial " << trial;
    EXPECT_LE(t.kept_of(Source::kNoise), t.in_of(Source::kNoise) / 20) << "trial " << trial;
    for (std::size_t i = 0; i < 4; ++i) {
      all.in[i] += t.in[i];
      all.kept[i] += t.kept[i];
    }
  }
  expect_accounting(filter.totals());
  const double noise_kept =
      static_cast<double>(all.kept_of(Source::kNoise)) / static_cast<double>(all.in_of(Source::kNoise));
  std::printf("[ measured ] noise %llu in, %llu kept (%.3f %% kept, reduction %.2f %%); blob %llu/%llu kept\n",
              static_cast<unsigned long long>(all.in_of(Source::kNoise)),
              static_cast<unsigned long long>(all.kept_of(Source::kNoise)), 100.0 * noise_kept,
              100.0 * (1 - noise_kept), static_cast<unsigned long long>(all.kept_of(Source::kBlob)),
              static_cast<unsigned long long>(all.in_of(Source::kBlob)));
  RecordProperty("noise_kept_percent", std::to_string(100.0 * noise_kept));
  EXPECT_LT(noise_kept, 0.05);
}

TEST(GridSpatialFilter, PaperLikeRateReduction) {
  // GIVEN the paper's operating point: about 30k ev/s in, mostly noise, with a small faint LED
  testing::BlinkingBlob blob;
  blob.x0_px = 500.5;
  blob.y0_px = 300.5;
  blob.radius_px = 1.2;  // 5 pixels
  blob.blink_hz = 1000;
  blob.p_fire = 0.2;
  blob.max_events_per_edge = 1;
  LabelledStream s;
  testing::add_blinking_blob(s, blob, kEvk4Geometry, 0, 1'000'000, 5);
  testing::add_uniform_noise(s, kEvk4Geometry, 28'000, 0, 1'000'000, 6);
  s.sort_by_time();
  GridSpatialFilter filter({});
  // WHEN one second is filtered
  const Tally t = run_stream(filter, s, 0, 1'000'000);
  const GridFilterStats& st = filter.totals();
  std::printf("[ measured ] %llu ev/s in -> %llu ev/s out (reduction %.2f %%), LED %llu/%llu kept\n",
              static_cast<unsigned long long>(st.events_in), static_cast<unsigned long long>(st.events_out),
              100.0 * st.reduction(), static_cast<unsigned long long>(t.kept_of(Source::kBlob)),
              static_cast<unsigned long long>(t.in_of(Source::kBlob)));
  // THEN the output is the LED plus a small fraction of the noise (the paper reports 30k → 1–2k)
  EXPECT_GT(t.kept_of(Source::kBlob), t.in_of(Source::kBlob) * 9 / 10);
  EXPECT_LT(st.events_out, t.in_of(Source::kBlob) + 1'500);
  expect_accounting(st);
}

TEST(GridSpatialFilter, BorderPixelsStayInBounds) {
  // Border-heavy random streams through every combination of cell size and neighbourhood, with and
  // without an ROI at a corner and off the sensor. AddressSanitizer checks every table access.
  testing::StreamSpec spec;
  spec.count = 20'000;
  spec.p_border = 0.5;
  spec.p_gap = 0.0;
  spec.seed = 3;
  const std::vector<Event> events = testing::random_stream(spec);
  const std::array<RegionOfInterest, 4> rois{{{0, 0, 5}, {1279, 719, 30}, {-500, 2000, 10}, {640, 360, 1e12}}};
  for (const int cell_px : {1, 7, 16, 24, 720, 1280}) {
    for (const int radius : {0, 1, 3}) {
      GridSpatialFilter::Config c;
      c.cell_px = cell_px;
      c.neighbour_radius_cells = radius;
      c.min_events_per_cell = 1;
      c.relative_threshold = 0.0;
      GridSpatialFilter f(c);
      // With threshold 1 every touched cell is active: no ROI → everything is kept.
      f.accept(events);
      EXPECT_EQ(f.generate().size(), events.size()) << cell_px << " " << radius;
      for (const RegionOfInterest& roi : rois) {
        f.accept(events, &roi);
        expect_accounting(f.last_packet());
        for (const Event& e : f.generate()) ASSERT_TRUE(kEvk4Geometry.contains(e.x, e.y));
      }
    }
  }
  // A blob in the corner is kept whole.
  testing::BlinkingBlob blob;
  blob.x0_px = 0.0;
  blob.y0_px = 719.0;
  blob.radius_px = 5.0;
  LabelledStream s;
  testing::add_blinking_blob(s, blob, kEvk4Geometry, 0, 40'000, 9);
  s.sort_by_time();
  GridSpatialFilter f({});
  const Tally t = run_stream(f, s, 0, 40'000);
  EXPECT_GT(t.in_of(Source::kBlob), 0u);
  EXPECT_EQ(t.kept_of(Source::kBlob), t.in_of(Source::kBlob));
}

TEST(GridSpatialFilter, OutOfBoundsEventsAreCountedNotRetained) {
  GridSpatialFilter f({});
  std::vector<Event> events;
  for (int i = 0; i < 10; ++i) events.push_back(make_event(i, 100, 100, 1));
  events.push_back(make_event(10, 1280, 100, 1));
  events.push_back(make_event(11, 100, 720, 0));
  events.push_back(make_event(12, 65535, 65535, 0));
  f.accept(events);
  EXPECT_EQ(f.last_packet().out_of_bounds, 3u);
  EXPECT_EQ(f.generate().size(), 10u);
  expect_accounting(f.last_packet());
}

TEST(GridSpatialFilter, MillionEventPacket) {
  // GIVEN one packet of 10^6 dense events (every cell is active)
  testing::StreamSpec spec;
  spec.count = 1'000'000;
  spec.seed = 17;
  const std::vector<Event> events = testing::random_stream(spec);
  // WHEN the output buffer is smaller than what is kept, THEN the excess is counted as overflow
  GridSpatialFilter small({});
  small.accept(events);
  EXPECT_EQ(small.generate().size(), small.output_capacity());
  EXPECT_EQ(small.last_packet().overflow, events.size() - small.output_capacity());
  expect_accounting(small.last_packet());
  // WHEN it is large enough, THEN everything is kept, in input order
  GridSpatialFilter::Config c;
  c.output_capacity_events = 1'000'000;
  GridSpatialFilter big(c);
  big.accept(events);
  ASSERT_EQ(big.generate().size(), events.size());
  EXPECT_TRUE(std::equal(events.begin(), events.end(), big.generate().begin()));
  EXPECT_EQ(big.output_capacity(), 1'000'000u);
}

#if defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 33))
std::size_t heap_in_use() { return mallinfo2().uordblks; }
#else
std::size_t heap_in_use() { return 0; }  // no portable probe: the pointer checks below still run
#endif

TEST(GridSpatialFilter, NoAllocationAfterConstruction) {
  // GIVEN a varied set of packets, generated before measuring
  std::vector<LabelledStream> packets(6);
  for (std::size_t i = 0; i < packets.size(); ++i) {
    testing::BlinkingBlob blob;
    blob.x0_px = 100.0 + 150.0 * static_cast<double>(i);
    testing::add_blinking_blob(packets[i], blob, kEvk4Geometry, 0, kPacketUs, i);
    testing::add_uniform_noise(packets[i], kEvk4Geometry, 30'000.0 * static_cast<double>(i * i), 0, kPacketUs, 100 + i);
    packets[i].sort_by_time();
  }
  GridSpatialFilter f({});
  f.accept(packets[0].events);
  const Event* data = f.generate().data();
  const std::size_t capacity = f.output_capacity();
  const std::size_t heap_before = heap_in_use();
  // WHEN they are filtered many times, with and without ROI
  const RegionOfInterest roi{400, 360, 40};
  for (int round = 0; round < 50; ++round) {
    for (const LabelledStream& p : packets) {
      f.accept(p.events, round % 2 == 0 ? nullptr : &roi);
      // THEN the output lives in the same buffer and nothing was allocated
      ASSERT_EQ(f.generate().data(), data);
      ASSERT_EQ(f.output_capacity(), capacity);
    }
  }
  EXPECT_EQ(heap_in_use(), heap_before);
}

TEST(GridSpatialFilter, RoiRestrictsRetention) {
  // GIVEN two equal blobs far apart
  testing::BlinkingBlob a;
  a.x0_px = 300;
  a.y0_px = 300;
  testing::BlinkingBlob b = a;
  b.x0_px = 900;
  b.y0_px = 500;
  LabelledStream sa;
  LabelledStream sb;
  testing::add_blinking_blob(sa, a, kEvk4Geometry, 0, 40'000, 1);
  testing::add_blinking_blob(sb, b, kEvk4Geometry, 0, 40'000, 2);
  LabelledStream both = sa;
  for (std::size_t i = 0; i < sb.events.size(); ++i) both.add(sb.events[i], Source::kBar);  // label b as "other"
  testing::add_uniform_noise(both, kEvk4Geometry, 30'000, 0, 40'000, 3);
  both.sort_by_time();
  GridSpatialFilter f({});
  // WHEN there is no ROI, THEN both are kept
  const Tally none = run_stream(f, both, 0, 40'000);
  EXPECT_EQ(none.kept_of(Source::kBlob), none.in_of(Source::kBlob));
  EXPECT_EQ(none.kept_of(Source::kBar), none.in_of(Source::kBar));
  // WHEN the ROI is around a, THEN all of a and none of b are kept
  const RegionOfInterest roi_a{a.x0_px, a.y0_px, a.radius_px};
  const Tally only_a = run_stream(f, both, 0, 40'000, &roi_a);
  EXPECT_EQ(only_a.kept_of(Source::kBlob), only_a.in_of(Source::kBlob));
  EXPECT_EQ(only_a.kept_of(Source::kBar), 0u);
  // ... and every kept event lies in a cell that the ROI disc (radius + margin) reaches
  const double reach = a.radius_px + f.config().roi_margin_px + 16.0 * std::sqrt(2.0);
  f.accept(both.events, &roi_a);
  for (const Event& e : f.generate()) {
    EXPECT_LE(std::hypot(e.x - a.x0_px, e.y - a.y0_px), reach);
  }
  EXPECT_GT(f.last_packet().outside_roi, 0u);
  // WHEN the ROI is off the sensor, THEN nothing is kept
  const RegionOfInterest nowhere{-1000, -1000, 20};
  const Tally zero = run_stream(f, both, 0, 40'000, &nowhere);
  EXPECT_EQ(zero.kept_of(Source::kBlob) + zero.kept_of(Source::kBar) + zero.kept_of(Source::kNoise), 0u);
}

TEST(GridSpatialFilter, RelativeThresholdIsTakenInsideTheRoi) {
  // GIVEN a faint blob and a much brighter one, with a strict relative threshold
  testing::BlinkingBlob faint;
  faint.x0_px = 200;
  faint.y0_px = 200;
  faint.radius_px = 2;
  faint.p_fire = 0.3;
  faint.max_events_per_edge = 1;
  testing::BlinkingBlob bright;
  bright.x0_px = 1000;
  bright.y0_px = 500;
  bright.radius_px = 7;
  bright.max_events_per_edge = 3;
  LabelledStream s;
  testing::add_blinking_blob(s, faint, kEvk4Geometry, 0, kPacketUs, 1);
  LabelledStream sb;
  testing::add_blinking_blob(sb, bright, kEvk4Geometry, 0, kPacketUs, 2);
  for (const Event& e : sb.events) s.add(e, Source::kBar);
  s.sort_by_time();
  GridSpatialFilter::Config c;
  c.relative_threshold = 0.5;
  GridSpatialFilter f(c);
  // WHEN there is no ROI, THEN the bright blob sets the threshold and the faint one is lost
  const Tally none = run_stream(f, s, 0, kPacketUs);
  EXPECT_EQ(none.kept_of(Source::kBlob), 0u);
  EXPECT_EQ(none.kept_of(Source::kBar), none.in_of(Source::kBar));
  // WHEN the tracker's ROI is on the faint blob, THEN it is kept in full
  const RegionOfInterest roi{faint.x0_px, faint.y0_px, 3};
  const Tally inside = run_stream(f, s, 0, kPacketUs, &roi);
  EXPECT_EQ(inside.kept_of(Source::kBlob), inside.in_of(Source::kBlob));
  EXPECT_EQ(inside.kept_of(Source::kBar), 0u);
}

TEST(GridSpatialFilter, ActiveCellsLocateTheBlob) {
  testing::BlinkingBlob blob;
  blob.x0_px = 333;
  blob.y0_px = 222;
  LabelledStream s;
  testing::add_blinking_blob(s, blob, kEvk4Geometry, 0, kPacketUs, 4);
  testing::add_uniform_noise(s, kEvk4Geometry, 30'000, 0, kPacketUs, 5);
  s.sort_by_time();
  GridSpatialFilter f({});
  f.accept(s.events);
  ASSERT_FALSE(f.active_cells().empty());
  bool centre_found = false;
  for (const ActiveCell& c : f.active_cells()) {
    EXPECT_GE(c.events, f.last_threshold());
    // Active cells are those the blob touches.
    EXPECT_LE(std::abs(c.col * 16 + 8 - 333), 8 + 8 + 4);
    EXPECT_LE(std::abs(c.row * 16 + 8 - 222), 8 + 8 + 4);
    centre_found = centre_found || (c.col == 333 / 16 && c.row == 222 / 16);
  }
  EXPECT_TRUE(centre_found);
}

TEST(GridSpatialFilter, AccountingHoldsOnRandomConfigurations) {
  std::mt19937_64 rng(99);
  for (int trial = 0; trial < 100; ++trial) {
    GridSpatialFilter::Config c;
    c.cell_px = std::uniform_int_distribution<int>(1, 64)(rng);
    c.neighbour_radius_cells = std::uniform_int_distribution<int>(0, 3)(rng);
    c.min_events_per_cell = std::uniform_int_distribution<std::uint32_t>(1, 6)(rng);
    c.relative_threshold = std::uniform_real_distribution<double>(0, 1)(rng);
    c.output_capacity_events = std::uniform_int_distribution<std::size_t>(1, 5000)(rng);
    GridSpatialFilter f(c);
    testing::StreamSpec spec;
    spec.count = std::uniform_int_distribution<std::size_t>(0, 4000)(rng);
    spec.seed = rng();
    const std::vector<Event> events = testing::random_stream(spec);
    const RegionOfInterest roi{std::uniform_real_distribution<double>(-100, 1400)(rng),
                               std::uniform_real_distribution<double>(-100, 800)(rng),
                               std::uniform_real_distribution<double>(0, 300)(rng)};
    f.accept(events, trial % 2 == 0 ? nullptr : &roi);
    expect_accounting(f.last_packet());
    EXPECT_LE(f.generate().size(), c.output_capacity_events);
  }
}

TEST(GridSpatialFilter, RejectsInvalidRoi) {
  GridSpatialFilter f({});
  const std::vector<Event> events{make_event(0, 1, 1, 1)};
  const RegionOfInterest nan_roi{std::nan(""), 0, 1};
  const RegionOfInterest negative{0, 0, -1};
  EXPECT_THROW(f.accept(events, &nan_roi), std::invalid_argument);
  EXPECT_THROW(f.accept(events, &negative), std::invalid_argument);
}

}  // namespace
}  // namespace evlink::estimator
