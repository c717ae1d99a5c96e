#include "evlink/io/raw.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "evlink/core/error.hpp"
#include "evlink/io/raw_header.hpp"
#include "testing/generators.hpp"
#include "testing/shared_data.hpp"

namespace evlink::io {
namespace {

namespace fs = std::filesystem;

void write_bytes(const fs::path& p, const std::string& bytes) {
  // A fresh file each time: rewriting a truncated file makes ext4 flush it to disk (slow).
  fs::remove(p);
  std::ofstream out(p, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string read_bytes(const fs::path& p) { return evlink::testing::read_file(p); }

// OpenEB reference CSV: "x,y,p,t" lines, optional "%..." header lines.
std::vector<Event> reference_events(const fs::path& csv_gz) {
  std::istringstream in(evlink::testing::read_file(csv_gz));
  std::vector<Event> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '%') continue;
    unsigned x = 0, y = 0, p = 0;
    long long t = 0;
    char c = 0;
    std::istringstream ls(line);
    ls >> x >> c >> y >> c >> p >> c >> t;
    out.push_back(make_event(t, static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y), static_cast<int>(p)));
  }
  return out;
}

struct ReadAll {
  std::vector<Event> events;
  std::vector<TriggerEvent> triggers;
  DecodeStats stats;
  StreamInfo info;
};

ReadAll read_all(const fs::path& p, const ReadOptions& options = {}, std::size_t span = 4096) {
  auto reader = open_raw_reader(p, options);
  ReadAll r;
  std::vector<Event> buf(span);
  for (;;) {
    const std::size_t n = reader->read(buf, &r.triggers);
    if (n == 0) break;
    r.events.insert(r.events.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
  }
  EXPECT_EQ(reader->read(buf, &r.triggers), 0u);  // stays at the end
  r.stats = reader->stats();
  r.info = reader->info();
  return r;
}

std::size_t word_size(Format f) { return f == Format::kEvt3 ? 2 : f == Format::kEvt2 ? 4 : 8; }

// ----------------------------------------------------------------------------- real files

struct RealFile {
  const char* raw;
  const char* csv;
  Format format;
  Geometry geometry;
  std::uint64_t data_offset;
  std::uint64_t words;
  TimeUs shift;  // Metavision's default time shift for this file
};

class RawRealFile : public ::testing::TestWithParam<RealFile> {};

TEST_P(RawRealFile, DecodesExactlyLikeOpenEb) {
  const RealFile& f = GetParam();
  EVLINK_REQUIRE_SHARED(raw, std::string("prophesee/") + f.raw);
  EVLINK_REQUIRE_SHARED(csv, std::string("prophesee/reference/") + f.csv);
  const std::vector<Event> expected = reference_events(csv);

  const ReadAll r = read_all(raw);
  EXPECT_EQ(r.info.format, f.format);
  EXPECT_EQ(r.info.geometry, f.geometry);
  EXPECT_EQ(r.info.data_offset, f.data_offset);
  EXPECT_EQ(r.stats.words, f.words);
  EXPECT_EQ(r.stats.trailing_bytes, 0u);
  EXPECT_EQ(r.stats.out_of_bounds + r.stats.reserved_words + r.stats.time_backwards + r.stats.orphan_vectors, 0u);
  ASSERT_EQ(r.events.size(), expected.size());
  EXPECT_TRUE(r.events == expected);

  // Tiny read spans and 64-byte input buffers: state crosses every boundary.
  ReadOptions small;
  small.buffer_bytes = 64;
  const ReadAll s = read_all(raw, small, 37);
  EXPECT_TRUE(s.events == expected);
  EXPECT_EQ(s.triggers, r.triggers);
  EXPECT_EQ(s.stats.words, f.words);
  EXPECT_EQ(read_all(raw, small, 1).events.size(), expected.size());

  ReadOptions shifted;
  shifted.time_shift = true;
  const ReadAll t = read_all(raw, shifted);
  ASSERT_EQ(t.events.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); i += 997) EXPECT_EQ(t.events[i].t, expected[i].t - f.shift);
  EXPECT_EQ(t.events.back().t, expected.back().t - f.shift);
}

INSTANTIATE_TEST_SUITE_P(
    Prophesee, RawRealFile,
    ::testing::Values(RealFile{"expelliarmus_evt3_sample.raw", "expelliarmus_evt3_sample.cd.csv.gz", Format::kEvt3,
                               {1280, 720}, 166, 308943, 11714560},
                      RealFile{"ecc_evt3_trigger.raw", "ecc_evt3_trigger.cd.csv.gz", Format::kEvt3, {1280, 720}, 42,
                               379148, 14217216},
                      RealFile{"faery_evt2.raw", "faery_evt2.cd.csv.gz", Format::kEvt2, {640, 480}, 166, 527244,
                               913716224},
                      RealFile{"expelliarmus_evt2_sample.raw", "expelliarmus_evt2_sample.cd.csv.gz", Format::kEvt2,
                               {640, 480}, 164, 542607, 1317888}));

TEST(RawReader, EccTriggersMatchReference) {
  EVLINK_REQUIRE_SHARED(raw, "prophesee/ecc_evt3_trigger.raw");
  EVLINK_REQUIRE_SHARED(csv, "prophesee/reference/ecc_evt3_trigger.trigger.csv");
  std::istringstream in(evlink::testing::read_file(csv));
  std::vector<TriggerEvent> expected;
  std::string line;
  while (std::getline(in, line)) {
    int value = 0, id = 0;
    long long t = 0;
    char c = 0;
    std::istringstream ls(line);
    if (ls >> value >> c >> id >> c >> t) {
      expected.push_back(TriggerEvent{t, static_cast<std::int16_t>(value), static_cast<std::int16_t>(id)});
    }
  }
  ASSERT_EQ(expected.size(), 2u);
  EXPECT_EQ(read_all(raw).triggers, expected);
  ReadOptions small;
  small.buffer_bytes = 64;
  EXPECT_EQ(read_all(raw, small, 37).triggers, expected);
}

// Writes events in random batches, each followed by the triggers up to the next batch (the
// order a converter produces: write(batch), then the triggers met while reading it).
void write_stream(const fs::path& p, Format f, Geometry g, EventSpan events, std::span<const TriggerEvent> triggers,
                  std::uint64_t seed) {
  auto w = open_raw_writer(p, f, g);
  std::mt19937_64 rng(seed);
  std::size_t next_trigger = 0;
  for (std::size_t i = 0; i < events.size();) {
    const std::size_t n = std::min<std::size_t>(events.size() - i, rng() % 3000 + 1);
    w->write(events.subspan(i, n));
    i += n;
    std::size_t k = next_trigger;
    while (k < triggers.size() && (i == events.size() || triggers[k].t < events[i].t)) ++k;
    w->write_triggers(triggers.subspan(next_trigger, k - next_trigger));
    next_trigger = k;
  }
  w->write_triggers(triggers.subspan(next_trigger));
  w->close();
}

struct Recorded {
  std::vector<Event> events;
  std::vector<TriggerEvent> triggers;
};

Recorded write_random(const fs::path& p, Format f, std::uint64_t seed, const evlink::testing::StreamSpec& spec) {
  Recorded rec{evlink::testing::random_stream(spec), {}};
  rec.triggers = evlink::testing::random_triggers(seed, 300, rec.events.front().t, rec.events.back().t);
  for (auto& tr : rec.triggers) tr.id = static_cast<std::int16_t>(tr.id + (seed % 7));
  write_stream(p, f, spec.geometry, rec.events, rec.triggers, seed);
  return rec;
}

TEST(RawRoundTrip, RealFilesThroughEveryWriter) {
  const fs::path dir = evlink::testing::temp_dir("raw_real");
  for (const char* name : {"expelliarmus_evt3_sample.raw", "ecc_evt3_trigger.raw", "faery_evt2.raw"}) {
    EVLINK_REQUIRE_SHARED(raw, std::string("prophesee/") + name);
    const ReadAll in = read_all(raw);
    for (const Format f : {Format::kEvt3, Format::kEvt2, Format::kEvt21}) {
      const fs::path out = dir / (std::string(format_name(f)) + "_" + name);
      write_stream(out, f, in.info.geometry, in.events, in.triggers, 1);
      const ReadAll back = read_all(out);
      EXPECT_TRUE(back.events == in.events) << name << " " << format_name(f);
      EXPECT_EQ(back.triggers, in.triggers);
      EXPECT_EQ(back.info.geometry, in.info.geometry);
      EXPECT_EQ(back.stats.time_backwards + back.stats.out_of_bounds + back.stats.reserved_words, 0u);
    }
  }
  fs::remove_all(dir);
}

// ----------------------------------------------------------------------------- writer

TEST(RawRoundTrip, RandomStreamsWithTriggersAllFormats) {
  const fs::path dir = evlink::testing::temp_dir("raw_rt");
  for (const Format f : {Format::kEvt3, Format::kEvt2, Format::kEvt21}) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      evlink::testing::StreamSpec spec;
      spec.seed = seed * 11;
      spec.count = 40'000;
      spec.geometry = seed == 2 ? Geometry{640, 480} : kEvk4Geometry;
      spec.p_run = 0.3;
      spec.p_gap = 0.002;
      spec.t0 = seed == 3 ? (TimeUs{1} << 34) - 20'000'000 : 0;  // crosses the EVT2 wrap
      spec.max_gap_us = seed == 3 ? 60'000'000 : 20'000'000;
      const fs::path p = dir / ("rt_" + std::to_string(seed) + "." + format_name(f) + ".raw");
      const Recorded rec = write_random(p, f, seed, spec);
      ReadOptions opt;
      opt.buffer_bytes = 4000 + seed;  // not a multiple of any word size
      const ReadAll r = read_all(p, opt, 37 + seed);
      EXPECT_EQ(r.info.format, f);
      EXPECT_EQ(r.info.geometry, spec.geometry);
      ASSERT_EQ(r.events.size(), rec.events.size());
      EXPECT_TRUE(r.events == rec.events) << format_name(f) << " seed " << seed;
      EXPECT_EQ(r.triggers, rec.triggers) << format_name(f) << " seed " << seed;
      EXPECT_EQ(r.stats.time_backwards, 0u);
      EXPECT_EQ(r.stats.words_before_time_base, 0u);
      EXPECT_FALSE(fs::exists(fs::path(p.string() + ".partial")));
    }
  }
  fs::remove_all(dir);
}

TEST(RawWriter, HeaderIsWhatMetavisionOpens) {
  const fs::path dir = evlink::testing::temp_dir("raw_hdr");
  auto w = open_raw_writer(dir / "a.raw", Format::kEvt3, kEvk4Geometry);
  w->write(std::vector<Event>{make_event(5, 1, 2, 1)});
  w->close();
  const std::string bytes = read_bytes(dir / "a.raw");
  const std::string header = bytes.substr(0, bytes.find("% end\n") + 6);
  EXPECT_EQ(header, format_raw_header(Format::kEvt3, kEvk4Geometry));
  for (const char* line : {"% evt 3.0\n", "% format EVT3;height=720;width=1280\n", "% geometry 1280x720\n",
                           "% camera_integrator_name Prophesee\n", "% plugin_integrator_name Prophesee\n"}) {
    EXPECT_NE(header.find(line), std::string::npos) << line;
  }
  EXPECT_EQ((bytes.size() - header.size()) % 2, 0u);
  fs::remove_all(dir);
}

TEST(RawWriter, RejectsBadEventsAndLeavesNoFile) {
  const fs::path dir = evlink::testing::temp_dir("raw_bad");
  const fs::path p = dir / "bad.raw";
  for (const Format f : {Format::kEvt3, Format::kEvt2, Format::kEvt21}) {
    {
      auto w = open_raw_writer(p, f, Geometry{640, 480});
      w->write(std::vector<Event>{make_event(10, 0, 0, 0), make_event(20, 1, 1, 1)});
      try {
        w->write(std::vector<Event>{make_event(30, 0, 0, 0), make_event(19, 0, 0, 0)});
        FAIL() << "time going backwards accepted";
      } catch (const FormatError& e) {
        EXPECT_EQ(e.file(), p.string());
        EXPECT_EQ(e.offset(), 3u);
        // A writer names the offending event by its index, not as a byte offset.
        EXPECT_EQ(e.offset_kind(), OffsetKind::kEvent);
        EXPECT_NE(std::string(e.what()).find(": event 3: "), std::string::npos) << e.what();
      }
      try {
        w->write(std::vector<Event>{make_event(40, 640, 0, 0)});
        FAIL() << "x outside the geometry accepted";
      } catch (const FormatError& e) {
        EXPECT_EQ(e.offset(), 2u);
      }
      EXPECT_THROW(w->write(std::vector<Event>{make_event(40, 0, 480, 0)}), FormatError);
      EXPECT_THROW(w->write(std::vector<Event>{make_event(TimeUs{1} << 41, 0, 0, 0)}), FormatError);
      try {
        w->write_triggers(std::vector<TriggerEvent>{{50, 0, 99}});
        FAIL() << "trigger channel 99 accepted";
      } catch (const FormatError& e) {
        EXPECT_EQ(e.offset_kind(), OffsetKind::kTrigger);
        EXPECT_NE(std::string(e.what()).find(": trigger 0: "), std::string::npos) << e.what();
      }
      // Triggers may still fall inside the latest batch, not before it.
      w->write(std::vector<Event>{make_event(100, 0, 0, 0)});
      w->write(std::vector<Event>{make_event(200, 0, 0, 0)});
      EXPECT_NO_THROW(w->write_triggers(std::vector<TriggerEvent>{{150, 1, 0}}));
      EXPECT_THROW(w->write_triggers(std::vector<TriggerEvent>{{60, 1, 0}}), FormatError);
      EXPECT_TRUE(fs::exists(fs::path(p.string() + ".partial")));
    }  // destroyed without close()
    EXPECT_FALSE(fs::exists(p));
    EXPECT_FALSE(fs::exists(fs::path(p.string() + ".partial")));
  }
  auto w = open_raw_writer(p, Format::kEvt3, kEvk4Geometry);
  w->close();
  EXPECT_THROW(w->write(std::vector<Event>{make_event(1, 0, 0, 0)}), Error);
  EXPECT_THROW(w->close(), Error);
  EXPECT_EQ(read_all(p).events.size(), 0u);
  EXPECT_THROW((void)open_raw_writer(dir / "x.raw", Format::kDat, kEvk4Geometry), Error);
  EXPECT_THROW((void)open_raw_writer(dir / "x.raw", Format::kEvt3, Geometry{}), Error);
  EXPECT_THROW((void)open_raw_writer(dir / "no" / "such" / "x.raw", Format::kEvt3, kEvk4Geometry), IoError);
  fs::remove_all(dir);
}

// ----------------------------------------------------------------------------- bad input

// Every prefix of a file either fails with a FormatError naming the file, or decodes to a prefix
// of the whole file's events with the cut-off partial word counted.
void check_every_truncation(const std::string& bytes, const fs::path& dir, const std::string& tag) {
  const fs::path p = dir / (tag + ".raw");
  write_bytes(p, bytes);
  const ReadAll full = read_all(p);
  const std::size_t ws = word_size(full.info.format);
  std::size_t errors = 0;
  for (std::size_t cut = 0; cut <= bytes.size(); ++cut) {
    write_bytes(p, bytes.substr(0, cut));
    try {
      ReadOptions opt;
      opt.buffer_bytes = 96;
      const ReadAll r = read_all(p, opt, 33);
      ASSERT_LE(r.events.size(), full.events.size()) << cut;
      ASSERT_TRUE(std::equal(r.events.begin(), r.events.end(), full.events.begin())) << tag << " cut " << cut;
      ASSERT_EQ(r.stats.trailing_bytes, (cut - r.info.data_offset) % ws) << cut;
      ASSERT_TRUE(std::equal(r.triggers.begin(), r.triggers.end(), full.triggers.begin()));
      if (cut == bytes.size()) {
        EXPECT_EQ(r.events.size(), full.events.size());
      }
    } catch (const FormatError& e) {
      ++errors;
      ASSERT_EQ(e.file(), p.string());
      ASSERT_LE(e.offset(), cut);
      ASSERT_LT(cut, full.info.data_offset) << "payload truncation must not throw";
    }
  }
  EXPECT_GT(errors, 0u);  // cuts inside the header
}

TEST(RawReader, EveryTruncationOfSmallFiles) {
  const fs::path dir = evlink::testing::temp_dir("raw_cut");
  if (const auto ecc = evlink::testing::shared_file("prophesee/ecc_evt3_trigger.raw")) {
    const std::string all = read_bytes(*ecc);
    // Header and the words around the first trigger (OTHERS/CONTINUED and all).
    const std::string head = all.substr(0, 42);
    check_every_truncation(head + all.substr(42 + 2 * 105560, 1500), dir, "ecc");
  }
  for (const Format f : {Format::kEvt3, Format::kEvt2, Format::kEvt21}) {
    evlink::testing::StreamSpec spec;
    spec.count = 300;
    spec.p_run = 0.5;
    const fs::path p = dir / "src.raw";
    write_random(p, f, 5, spec);
    check_every_truncation(read_bytes(p), dir, format_name(f));
  }
  fs::remove_all(dir);
}

TEST(RawReader, BadFilesGiveTypedErrors) {
  const fs::path dir = evlink::testing::temp_dir("raw_badin");
  const fs::path p = dir / "f.raw";
  const auto expect_format_error = [&](const std::string& bytes, const char* what) {
    write_bytes(p, bytes);
    try {
      (void)read_all(p);
      ADD_FAILURE() << what << ": no error";
    } catch (const FormatError& e) {
      EXPECT_EQ(e.file(), p.string()) << what;
    }
  };
  expect_format_error("", "empty file");
  expect_format_error(std::string("\x8b\x2d\x01\x20", 4), "no header");
  expect_format_error("% date 2026-01-01\n% end\n\x8b\x2d", "no format");
  expect_format_error("% format EVT7;height=720;width=1280\n% end\n", "unknown format");
  expect_format_error("% format DIFF3D;height=720;width=1280\n% end\n", "unsupported format");
  expect_format_error("% format EVT3;height=720;width=1280\n% end", "truncated header");
  std::mt19937_64 rng(99);
  std::string noise(5000, '\0');
  for (char& c : noise) c = static_cast<char>(rng() & 0xFF);
  noise[0] = 'x';
  expect_format_error(noise, "random bytes");
  EXPECT_THROW((void)open_raw_reader(dir / "missing.raw"), IoError);
  fs::remove_all(dir);
}

TEST(RawReader, RandomPayloadIsDecodedWithCountedRecoveries) {
  const fs::path dir = evlink::testing::temp_dir("raw_noise");
  const fs::path p = dir / "n.raw";
  std::mt19937_64 rng(4);
  for (const Format f : {Format::kEvt3, Format::kEvt2, Format::kEvt21}) {
    for (int round = 0; round < 4; ++round) {
      std::string payload(20'000 + static_cast<std::size_t>(round), '\0');
      for (char& c : payload) c = static_cast<char>(rng() & 0xFF);
      write_bytes(p, format_raw_header(f, Geometry{640, 480}) + payload);
      const ReadAll r = read_all(p);
      const std::size_t ws = word_size(f);
      EXPECT_EQ(r.stats.words, payload.size() / ws);
      EXPECT_EQ(r.stats.trailing_bytes, payload.size() % ws);
      for (const Event& e : r.events) ASSERT_TRUE(Geometry({640, 480}).contains(e.x, e.y));
      EXPECT_GT(r.stats.out_of_bounds + r.stats.reserved_words, 0u);
    }
  }
  // Header only: an empty stream.
  write_bytes(p, format_raw_header(Format::kEvt3, kEvk4Geometry));
  const ReadAll empty = read_all(p);
  EXPECT_TRUE(empty.events.empty());
  EXPECT_EQ(empty.stats.words, 0u);
  // Odd byte count after whole words.
  write_bytes(p, format_raw_header(Format::kEvt2, kEvk4Geometry) + std::string("\x00\x00\x00\x80\x00\x00", 6));
  EXPECT_EQ(read_all(p).stats.trailing_bytes, 2u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace evlink::io
