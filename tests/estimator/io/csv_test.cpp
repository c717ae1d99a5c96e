#include "evlink/io/csv.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "evlink/core/error.hpp"
#include "testing/generators.hpp"
#include "testing/shared_data.hpp"

namespace evlink::io {
namespace {

std::vector<Event> read_all(EventReader& r, std::size_t batch = 1000) {
  std::vector<Event> all;
  std::vector<Event> buf(batch);
  while (const std::size_t n = r.read(buf)) all.insert(all.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
  return all;
}

std::vector<Event> read_text(std::string_view text) {
  const auto r = open_csv_memory_reader(text, "mem.csv");
  return read_all(*r);
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spill(const std::filesystem::path& p, std::string_view text) {
  std::ofstream out(p, std::ios::binary);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
}

void write_all(const std::filesystem::path& path, Geometry g, const std::vector<Event>& events) {
  auto w = open_csv_writer(path, g);
  for (std::size_t i = 0; i < events.size(); i += 1000) {
    w->write(EventSpan(events).subspan(i, std::min<std::size_t>(1000, events.size() - i)));
  }
  w->close();
}

// Error expected on `line` with `needle` in its message.
void expect_error(std::string_view text, std::uint64_t line, const std::string& needle) {
  try {
    (void)read_text(text);
    ADD_FAILURE() << "no error for: " << text;
  } catch (const FormatError& e) {
    EXPECT_EQ(e.offset(), line) << e.what();
    EXPECT_EQ(e.file(), "mem.csv");
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("mem.csv:line " + std::to_string(line)), std::string::npos) << e.what();
  }
}

TEST(Csv, RoundTripRandomStreams) {
  const auto dir = testing::temp_dir("csv_rt");
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const auto events = testing::random_stream({.seed = seed, .count = 20'000, .t0 = (seed == 3) ? TimeUs{1} << 45 : 0});
    const auto path = dir / ("s" + std::to_string(seed) + ".csv");
    write_all(path, kEvk4Geometry, events);
    EXPECT_FALSE(std::filesystem::exists(path.string() + ".partial"));
    for (const std::size_t buffer : {std::size_t{64}, std::size_t{1000}, std::size_t{1} << 20}) {
      const auto r = open_csv_reader(path, ReadOptions{.buffer_bytes = buffer});
      EXPECT_EQ(r->info().geometry, kEvk4Geometry);
      EXPECT_EQ(read_all(*r, 333), events) << "buffer " << buffer;
    }
  }
  // Without geometry: no header line, coordinates up to 65535.
  const std::vector<Event> wide = {make_event(0, 65535, 65535, 1), make_event(1, 0, 0, 0)};
  write_all(dir / "wide.csv", Geometry{}, wide);
  EXPECT_EQ(slurp(dir / "wide.csv"), "65535,65535,1,0\n0,0,0,1\n");
  const auto r = open_csv_reader(dir / "wide.csv");
  EXPECT_FALSE(r->info().geometry.known());
  EXPECT_EQ(read_all(*r), wide);
  std::filesystem::remove_all(dir);
}

TEST(Csv, WriterFormat) {
  const auto dir = testing::temp_dir("csv_fmt");
  write_all(dir / "a.csv", kEvk4Geometry, {make_event(5, 1, 2, 1), make_event(9223372036854775807, 1279, 719, 0)});
  EXPECT_EQ(slurp(dir / "a.csv"), "%geometry:1280,720\n1,2,1,5\n1279,719,0,9223372036854775807\n");
  auto w = open_csv_writer(dir / "b.csv", kEvk4Geometry);
  w->write(std::vector<Event>{make_event(5, 0, 0, 0)});
  try {
    w->write(std::vector<Event>{make_event(4, 0, 0, 0)});
    ADD_FAILURE();
  } catch (const FormatError& e) {
    EXPECT_EQ(e.offset(), 3u);  // would have been line 3 (after %geometry and one event)
  }
  EXPECT_THROW(w->write(std::vector<Event>{make_event(6, 1280, 0, 0)}), FormatError);
  EXPECT_THROW(w->write(std::vector<Event>{make_event(-1, 0, 0, 0)}), FormatError);
  EXPECT_THROW(w->write(std::vector<Event>{Event{0, 0, -1, 0, 7}}), FormatError);
  w->write_triggers(testing::random_triggers(2, 3, 0, 10));
  w->close();
  EXPECT_EQ(slurp(dir / "b.csv"), "%geometry:1280,720\n0,0,0,5\n");
  EXPECT_THROW(w->close(), Error);
  {
    auto unfinished = open_csv_writer(dir / "c.csv", kEvk4Geometry);
    unfinished->write(std::vector<Event>{make_event(1, 1, 1, 1)});
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "c.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "c.csv.partial"));
  std::filesystem::remove_all(dir);
}

// The reference decodes: reading them and writing them back reproduces the text byte for byte.
TEST(Csv, ReadsAndRewritesTheReferenceDecodes) {
  struct Ref {
    const char* file;
    std::size_t count;
    std::uint64_t on, sum_x, sum_y;
    TimeUs sum_t;
    Event first, last;
  };
  const Ref refs[] = {
      {"prophesee/reference/expelliarmus_evt3_sample.cd.csv.gz", 219596, 115532, 159113225, 85638051, 2574324900467,
       make_event(11718656, 874, 200, 0), make_event(11727457, 1218, 572, 1)},
      {"prophesee/reference/ecc_evt3_trigger.cd.csv.gz", 82469, 41439, 42078718, 31656267, 1222326831810,
       make_event(14224870, 354, 604, 1), make_event(15476187, 15, 157, 0)},
  };
  const auto dir = testing::temp_dir("csv_ref");
  for (const Ref& ref : refs) {
    EVLINK_REQUIRE_SHARED(gz, ref.file);
    const std::string text = testing::read_file(gz);
    spill(dir / "ref.csv", text);
    const auto r = open_csv_reader(dir / "ref.csv");
    EXPECT_EQ(r->info().geometry, kEvk4Geometry);
    const auto events = read_all(*r, 4096);
    ASSERT_EQ(events.size(), ref.count);
    std::uint64_t on = 0, sx = 0, sy = 0;
    TimeUs st = 0;
    for (const Event& e : events) {
      on += static_cast<std::uint64_t>(e.p);
      sx += e.x;
      sy += e.y;
      st += e.t;
    }
    EXPECT_EQ(on, ref.on);
    EXPECT_EQ(sx, ref.sum_x);
    EXPECT_EQ(sy, ref.sum_y);
    EXPECT_EQ(st, ref.sum_t);
    EXPECT_EQ(events.front(), ref.first);
    EXPECT_EQ(events.back(), ref.last);
    EXPECT_EQ(r->stats().words, ref.count + 1);  // lines, with %geometry

    write_all(dir / "again.csv", r->info().geometry, events);
    EXPECT_TRUE(slurp(dir / "again.csv") == text) << ref.file;
  }
  std::filesystem::remove_all(dir);
}

TEST(Csv, ToleratedLayouts) {
  const std::vector<Event> two = {make_event(5, 1, 2, 1), make_event(6, 3, 4, 0)};
  EXPECT_EQ(read_text("1,2,1,5\n3,4,0,6\n"), two);
  EXPECT_EQ(read_text("1,2,1,5\r\n3,4,0,6\r\n"), two);
  EXPECT_EQ(read_text("1,2,1,5\n3,4,0,6\n  "), two);  // blank text after the last newline
  EXPECT_EQ(read_text("1,2,1,5\n3,4,0,6\n\n"), two);
  EXPECT_EQ(read_text("1,2,1,5\r\n\r\n3,4,0,6\r\n\r\n"), two);
  EXPECT_EQ(read_text(" 1 , 2,\t1 ,5 \n3,4,0,6\n"), two);
  EXPECT_EQ(read_text("x,y,p,t\n1,2,1,5\n3,4,0,6\n"), two);
  EXPECT_TRUE(read_text("").empty());
  EXPECT_TRUE(read_text("\n\n").empty());
  const auto r = open_csv_memory_reader("%geometry:4,5\r\n% source: test\n1,2,1,5\n3,4,0,6\n");
  EXPECT_EQ(r->info().geometry, (Geometry{4, 5}));
  EXPECT_EQ(r->info().header.at("source"), "test");
  EXPECT_EQ(read_all(*r), two);
}

TEST(Csv, ErrorsNameTheFileAndLine) {
  expect_error("1,2,1,5\na,2,1,6\n", 2, "field x 'a'");
  expect_error("1,2,1,5\n1,2,1\n", 2, "wrong field count");
  expect_error("1,2,1,5\n1,2,1,6,7\n", 2, "wrong field count");
  expect_error("1,2,1,5\n1,2,,6\n", 2, "field p is empty");
  expect_error("1,2,1,5\n1,2,1,\n", 2, "field t is empty");
  expect_error("1,2,1,5\n1,2,2,6\n", 2, "polarity must be 0 or 1");
  expect_error("1,2,-1,5\n", 1, "field p '-1'");
  expect_error("1,2,1,-5\n", 1, "negative time");
  expect_error("1,2,1,5x\n", 1, "field t is not a decimal integer");
  expect_error("1,2,1,99999999999999999999\n", 1, "out of range");
  expect_error("65536,2,1,5\n", 1, "above 65535");
  expect_error("%geometry:10,10\n\n9,9,1,5\n10,9,1,6\n", 4, "outside the geometry 10x10");
  expect_error("%geometry:10,10\n9,10,1,5\n", 2, "outside the geometry");
  expect_error("1,2,1,5\n1,2,1,4\n", 2, "time goes backwards");
  expect_error("1,2,1,5\n%geometry:10,10\n", 2, "header line after the first event");
  expect_error("%geometry:10\n", 1, "%geometry:W,H");
  expect_error("%geometry:0,10\n", 1, "1..65535");
  expect_error("x,y,p,t\nx,y,p,t\n", 2, "field x 'x'");
  expect_error("1;2;1;5\n", 1, "field x is not a decimal integer");
  expect_error("1,2,1,5\n3,4,0,6", 2, "no newline");
  expect_error("%geometry:10,10", 1, "no newline");
}

TEST(Csv, TruncationAtEveryByteIsAPrefixOrAnError) {
  const std::string text = "%geometry:100,100\n1,2,1,5\n13,24,0,16\n99,99,1,1700\n";
  const auto full = read_text(text);
  ASSERT_EQ(full.size(), 3u);
  for (std::size_t cut = 0; cut <= text.size(); ++cut) {
    try {
      const auto part = read_text(std::string_view(text).substr(0, cut));
      ASSERT_LE(part.size(), full.size());
      EXPECT_TRUE(std::equal(part.begin(), part.end(), full.begin())) << "cut " << cut;
    } catch (const FormatError& e) {
      EXPECT_EQ(e.file(), "mem.csv");
      EXPECT_GE(e.offset(), 1u);
    }
  }
}

TEST(Csv, RandomBytesNeverCrash) {
  std::mt19937_64 rng(77);
  const char alphabet[] = "0123456789,,,\n\n\r -%xgeomtry:";
  for (int trial = 0; trial < 5000; ++trial) {
    std::string text(rng() % 120, ' ');
    for (auto& c : text) c = (trial % 2 == 0) ? alphabet[rng() % (sizeof alphabet - 1)] : static_cast<char>(rng());
    try {
      const auto events = read_text(text);
      EXPECT_TRUE(is_time_sorted(events));
    } catch (const FormatError&) {
    }
  }
}

TEST(Csv, OverlongLinesAreRefused) {
  const auto dir = testing::temp_dir("csv_long");
  spill(dir / "long.csv", "1,2,1,5\n" + std::string(100 * 1024, '1') + "\n");
  const auto r = open_csv_reader(dir / "long.csv", ReadOptions{.buffer_bytes = 256});
  try {
    (void)read_all(*r);
    ADD_FAILURE();
  } catch (const FormatError& e) {
    EXPECT_EQ(e.offset(), 2u);
    EXPECT_NE(std::string(e.what()).find("line longer"), std::string::npos);
  }
  std::filesystem::remove_all(dir);
  EXPECT_THROW((void)open_csv_reader(dir / "missing.csv"), IoError);
}

}  // namespace
}  // namespace evlink::io
