#include "evlink/io/dat.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <fstream>
#include <random>

#include "evlink/core/error.hpp"
#include "testing/generators.hpp"
#include "testing/shared_data.hpp"

namespace evlink::io {
namespace {

// RFC 1321 MD5, enough to check the README's digest of a decoded CSV body.
std::string md5_hex(std::string_view data) {
  static constexpr std::array<std::uint32_t, 64> kK = [] {
    std::array<std::uint32_t, 64> k{};
    // floor(abs(sin(i + 1)) * 2^32), tabulated to avoid floating point at test time.
    const std::uint32_t t[64] = {
        0xd76aa478, 0xe8c7b756, 0x242070db, 0xc1bdceee, 0xf57c0faf, 0x4787c62a, 0xa8304613, 0xfd469501,
        0x698098d8, 0x8b44f7af, 0xffff5bb1, 0x895cd7be, 0x6b901122, 0xfd987193, 0xa679438e, 0x49b40821,
        0xf61e2562, 0xc040b340, 0x265e5a51, 0xe9b6c7aa, 0xd62f105d, 0x02441453, 0xd8a1e681, 0xe7d3fbc8,
        0x21e1cde6, 0xc33707d6, 0xf4d50d87, 0x455a14ed, 0xa9e3e905, 0xfcefa3f8, 0x676f02d9, 0x8d2a4c8a,
        0xfffa3942, 0x8771f681, 0x6d9d6122, 0xfde5380c, 0xa4beea44, 0x4bdecfa9, 0xf6bb4b60, 0xbebfbc70,
        0x289b7ec6, 0xeaa127fa, 0xd4ef3085, 0x04881d05, 0xd9d4d039, 0xe6db99e5, 0x1fa27cf8, 0xc4ac5665,
        0xf4292244, 0x432aff97, 0xab9423a7, 0xfc93a039, 0x655b59c3, 0x8f0ccc92, 0xffeff47d, 0x85845dd1,
        0x6fa87e4f, 0xfe2ce6e0, 0xa3014314, 0x4e0811a1, 0xf7537e82, 0xbd3af235, 0x2ad7d2bb, 0xeb86d391};
    for (int i = 0; i < 64; ++i) k[static_cast<std::size_t>(i)] = t[i];
    return k;
  }();
  static constexpr int kShift[64] = {7, 12, 17, 22, 7, 12, 17, 22, 7, 12, 17, 22, 7, 12, 17, 22,
                                     5, 9,  14, 20, 5, 9,  14, 20, 5, 9,  14, 20, 5, 9,  14, 20,
                                     4, 11, 16, 23, 4, 11, 16, 23, 4, 11, 16, 23, 4, 11, 16, 23,
                                     6, 10, 15, 21, 6, 10, 15, 21, 6, 10, 15, 21, 6, 10, 15, 21};
  std::string msg(data);
  const std::uint64_t bits = static_cast<std::uint64_t>(data.size()) * 8;
  msg.push_back(static_cast<char>(0x80));
  while (msg.size() % 64 != 56) msg.push_back('\0');
  for (int i = 0; i < 8; ++i) msg.push_back(static_cast<char>((bits >> (8 * i)) & 0xFF));
  std::uint32_t h[4] = {0x67452301, 0xefcdab89, 0x98badcfe, 0x10325476};
  auto rotl = [](std::uint32_t v, int s) { return (v << s) | (v >> (32 - s)); };
  for (std::size_t off = 0; off < msg.size(); off += 64) {
    std::uint32_t m[16];
    for (int i = 0; i < 16; ++i) {
      m[i] = 0;
      for (int b = 3; b >= 0; --b) m[i] = (m[i] << 8) | static_cast<unsigned char>(msg[off + 4 * static_cast<std::size_t>(i) + static_cast<std::size_t>(b)]);
    }
    std::uint32_t a = h[0], b = h[1], c = h[2], d = h[3];
    for (int i = 0; i < 64; ++i) {
      std::uint32_t f = 0;
      int g = 0;
      if (i < 16) {
        f = (b & c) | (~b & d);
        g = i;
      } else if (i < 32) {
        f = (d & b) | (~d & c);
        g = (5 * i + 1) % 16;
      } else if (i < 48) {
        f = b ^ c ^ d;
        g = (3 * i + 5) % 16;
      } else {
        f = c ^ (b | ~d);
        g = (7 * i) % 16;
      }
      const std::uint32_t tmp = d;
      d = c;
      c = b;
      b = b + rotl(a + f + kK[static_cast<std::size_t>(i)] + m[g], kShift[i]);
      a = tmp;
    }
    h[0] += a;
    h[1] += b;
    h[2] += c;
    h[3] += d;
  }
  std::string hex;
  static constexpr char kDigits[] = "0123456789abcdef";
  for (const std::uint32_t v : h) {
    for (int i = 0; i < 4; ++i) {
      const auto byte = static_cast<unsigned>((v >> (8 * i)) & 0xFF);
      hex.push_back(kDigits[byte >> 4]);
      hex.push_back(kDigits[byte & 15]);
    }
  }
  return hex;
}

std::vector<Event> read_all(EventReader& r, std::size_t batch = 1000, std::vector<TriggerEvent>* triggers = nullptr) {
  std::vector<Event> all;
  std::vector<Event> buf(batch);
  while (const std::size_t n = r.read(buf, triggers)) all.insert(all.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
  return all;
}

std::vector<Event> read_memory(const std::string& bytes, DecodeStats* stats = nullptr) {
  const auto r = open_dat_memory_reader(
      std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), "mem.dat");
  auto events = read_all(*r);
  if (stats != nullptr) *stats = r->stats();
  return events;
}

void put32(std::string& s, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

// A hand-made DAT: header lines, type, size, then (t, x, y, p) records in the 14/14/4 layout.
std::string make_dat(const std::string& header, std::uint8_t type, std::uint8_t size,
                     const std::vector<std::array<std::uint32_t, 4>>& records) {
  std::string s = header;
  s.push_back(static_cast<char>(type));
  s.push_back(static_cast<char>(size));
  for (const auto& r : records) {
    put32(s, r[0]);
    put32(s, r[1] | (r[2] << 14) | (r[3] << 28));
  }
  return s;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_all(const std::filesystem::path& path, Geometry g, const std::vector<Event>& events) {
  auto w = open_dat_writer(path, g);
  for (std::size_t i = 0; i < events.size(); i += 777) {
    w->write(EventSpan(events).subspan(i, std::min<std::size_t>(777, events.size() - i)));
  }
  w->close();
}

TEST(Dat, TonicSampleMatchesTheReference) {
  EVLINK_REQUIRE_SHARED(path, "prophesee/tonic_sample_ncars.dat");
  const auto r = open_dat_reader(path);
  EXPECT_EQ(r->info().format, Format::kDat);
  EXPECT_EQ(r->info().data_offset, 93u);
  EXPECT_FALSE(r->info().geometry.known());
  EXPECT_EQ(r->info().header.at("Version"), "2");
  EXPECT_EQ(r->info().header.at("Date"), "2017-10-31 11:29:21");
  const auto events = read_all(*r, 100);
  ASSERT_EQ(events.size(), 2009u);
  std::uint64_t on = 0, sx = 0, sy = 0;
  TimeUs st = 0;
  std::string body;
  for (const Event& e : events) {
    on += static_cast<std::uint64_t>(e.p);
    sx += e.x;
    sy += e.y;
    st += e.t;
    body += std::to_string(e.x) + "," + std::to_string(e.y) + "," + std::to_string(e.p) + "," + std::to_string(e.t) + "\n";
  }
  EXPECT_EQ(on, 1350u);
  EXPECT_EQ(sx, 93457u);
  EXPECT_EQ(sy, 40463u);
  EXPECT_EQ(st, 98196680);
  EXPECT_EQ(events.front(), make_event(0, 25, 8, 0));
  EXPECT_EQ(events[1], make_event(35, 67, 35, 0));
  EXPECT_EQ(events[2], make_event(152, 56, 27, 1));
  EXPECT_EQ(events[3], make_event(202, 74, 39, 1));
  EXPECT_EQ(events[4], make_event(244, 49, 28, 1));
  EXPECT_EQ(events[2004], make_event(99642, 62, 0, 1));
  EXPECT_EQ(events[2005], make_event(99717, 74, 20, 1));
  EXPECT_EQ(events[2006], make_event(99742, 68, 34, 0));
  EXPECT_EQ(events[2007], make_event(99851, 51, 4, 1));
  EXPECT_EQ(events[2008], make_event(99952, 75, 28, 1));
  EXPECT_EQ(md5_hex(body), "54c87cf9446abd522a28cb0ee2259b1b");
  const DecodeStats& s = r->stats();
  EXPECT_EQ(s.words, 2009u);
  EXPECT_EQ(s.trailing_bytes + s.out_of_bounds + s.time_backwards + s.time_wraps, 0u);

  // The in-memory reader and tiny refill buffers give the same events.
  const std::string bytes = slurp(path);
  EXPECT_EQ(read_memory(bytes), events);
  for (const std::size_t buffer : {1u, 9u, 64u, 100u, 4096u}) {
    const auto small = open_dat_reader(path, ReadOptions{.buffer_bytes = buffer});
    EXPECT_EQ(read_all(*small, 7), events) << "buffer " << buffer;
  }
}

TEST(Dat, Md5HelperKnownAnswers) {
  EXPECT_EQ(md5_hex(""), "d41d8cd98f00b204e9800998ecf8427e");
  EXPECT_EQ(md5_hex("The quick brown fox jumps over the lazy dog"), "9e107d9d372bb6826bd81d3542a419d6");
}

TEST(Dat, RoundTripRandomStreams) {
  const auto dir = testing::temp_dir("dat_rt");
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const auto events = testing::random_stream({.seed = seed, .count = 30'000});
    const auto path = dir / ("s" + std::to_string(seed) + ".dat");
    write_all(path, kEvk4Geometry, events);
    EXPECT_FALSE(std::filesystem::exists(path.string() + ".partial"));
    const auto r = open_dat_reader(path, ReadOptions{.buffer_bytes = 1000});
    EXPECT_EQ(r->info().geometry, kEvk4Geometry);
    EXPECT_EQ(read_all(*r, 4096), events);
    EXPECT_EQ(r->stats().words, events.size());
  }
  // Unknown geometry: no Width/Height lines, any 14-bit coordinate.
  const auto wide = testing::random_stream({.seed = 9, .count = 5000, .geometry = {16384, 16384}});
  write_all(dir / "wide.dat", Geometry{}, wide);
  const auto r = open_dat_reader(dir / "wide.dat");
  EXPECT_FALSE(r->info().geometry.known());
  EXPECT_EQ(read_all(*r), wide);
  std::filesystem::remove_all(dir);
}

TEST(Dat, WriterHeaderIsMetavisionStyle) {
  const auto dir = testing::temp_dir("dat_hdr");
  write_all(dir / "a.dat", kEvk4Geometry, {make_event(7, 3, 4, 1)});
  const std::string s = slurp(dir / "a.dat");
  EXPECT_EQ(s.rfind("% Height 720\n% Version 2\n% Width 1280\n% date ", 0), 0u);
  const std::size_t end = s.find("% end\n");
  ASSERT_NE(end, std::string::npos);
  ASSERT_EQ(s.size(), end + 6 + 2 + 8);
  EXPECT_EQ(s[end + 6], 12);
  EXPECT_EQ(s[end + 7], 8);
  std::string rec;
  put32(rec, 7);
  put32(rec, 3u | (4u << 14) | (1u << 28));
  EXPECT_EQ(s.substr(end + 8), rec);
  std::filesystem::remove_all(dir);
}

TEST(Dat, TimeWrapsRoundTripAndUnwritableTimesAreRefused) {
  const auto dir = testing::temp_dir("dat_wrap");
  constexpr TimeUs kWrap = TimeUs{1} << 32;
  const std::vector<Event> crossing = {make_event(kWrap - 10, 1, 1, 1), make_event(kWrap + 5, 2, 2, 0),
                                       make_event(2 * kWrap - 1, 3, 3, 1), make_event(2 * kWrap + (kWrap / 2) - 2, 4, 4, 0)};
  write_all(dir / "wrap.dat", kEvk4Geometry, crossing);
  const auto r = open_dat_reader(dir / "wrap.dat");
  EXPECT_EQ(read_all(*r), crossing);
  EXPECT_EQ(r->stats().time_wraps, 2u);

  auto expect_refused = [&](const std::vector<Event>& events) {
    auto w = open_dat_writer(dir / "bad.dat", kEvk4Geometry);
    EXPECT_THROW(w->write(events), FormatError);
  };
  expect_refused({make_event(kWrap, 0, 0, 0)});                                   // first event beyond 32 bits
  expect_refused({make_event(kWrap - 1, 0, 0, 0), make_event(kWrap - 1 + (kWrap / 2), 0, 0, 0)});  // ambiguous step
  expect_refused({make_event(10, 0, 0, 0), make_event(9, 0, 0, 0)});              // backwards
  expect_refused({make_event(-1, 0, 0, 0)});                                      // negative
  expect_refused({make_event(0, 1280, 0, 0)});                                    // outside geometry
  expect_refused({make_event(0, 0, 720, 0)});
  expect_refused({Event{0, 0, 3, 0, 0}});                                          // polarity
  {
    auto w = open_dat_writer(dir / "big.dat", Geometry{});
    EXPECT_THROW(w->write(std::vector<Event>{make_event(0, 16384, 0, 0)}), FormatError);
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.dat"));
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.dat.partial"));
  std::filesystem::remove_all(dir);
}

TEST(Dat, WriterIsAtomicAndSingleUse) {
  const auto dir = testing::temp_dir("dat_atomic");
  {
    auto w = open_dat_writer(dir / "x.dat", kEvk4Geometry);
    w->write(testing::random_stream({.count = 100}));
  }  // destroyed without close()
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  auto w = open_dat_writer(dir / "y.dat", kEvk4Geometry);
  w->write_triggers(testing::random_triggers(1, 4, 0, 100));
  w->close();
  EXPECT_THROW(w->close(), Error);
  EXPECT_THROW(w->write(std::vector<Event>{make_event(0, 0, 0, 0)}), Error);
  const auto r = open_dat_reader(dir / "y.dat");
  EXPECT_TRUE(read_all(*r).empty());
  std::filesystem::remove_all(dir);
}

TEST(Dat, TruncationAtEveryByteNeverYieldsGarbage) {
  const std::vector<std::array<std::uint32_t, 4>> recs = {{1, 2, 3, 1}, {5, 6, 7, 0}, {9, 10, 11, 1}, {20, 1, 1, 0}};
  const std::string full = make_dat("% Version 2\n% Width 64\n% Height 32\n% end\n", 12, 8, recs);
  const std::size_t data = full.size() - 8 * recs.size();
  const auto expected = read_memory(full);
  ASSERT_EQ(expected.size(), 4u);
  for (std::size_t cut = 0; cut < full.size(); ++cut) {
    const std::string part = full.substr(0, cut);
    DecodeStats stats;
    try {
      const auto events = read_memory(part, &stats);
      ASSERT_GE(cut, data) << "cut " << cut << " inside the header decoded";
      const std::size_t whole = (cut - data) / 8;
      ASSERT_EQ(events.size(), whole);
      EXPECT_TRUE(std::equal(events.begin(), events.end(), expected.begin()));
      EXPECT_EQ(stats.trailing_bytes, (cut - data) % 8);
    } catch (const FormatError& e) {
      EXPECT_LT(cut, data) << e.what();
      EXPECT_EQ(e.file(), "mem.dat");
      EXPECT_LE(e.offset(), cut);
    }
  }
}

TEST(Dat, BadHeadersAndRecordsAreTypedErrors) {
  auto expect_error = [](const std::string& bytes, const std::string& needle, std::uint64_t offset) {
    try {
      (void)read_memory(bytes);
      ADD_FAILURE() << "no error for " << needle;
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_EQ(e.offset(), offset) << e.what();
    }
  };
  const std::string hdr = "% Version 2\n% end\n";  // 18 bytes
  expect_error("", "no event type", 0);
  expect_error(hdr, "no event type", 18);
  expect_error(hdr + "\x0c", "no event type", 18);
  expect_error("% Version 2\n% Da", "inside a header line", 12);
  expect_error(make_dat(hdr, 12, 4, {}), "event size 4", 19);
  expect_error(make_dat(hdr, 7, 8, {}), "unsupported event type 7", 18);
  expect_error(make_dat("% Width 12x\n", 0, 8, {}), "Width", 0);
  expect_error(make_dat("% Height 0\n", 0, 8, {}), "Height", 0);
  std::string bad_pol = make_dat(hdr, 0, 8, {{1, 1, 1, 0}, {2, 1, 1, 0}});
  bad_pol[bad_pol.size() - 1] = static_cast<char>(0x50);  // polarity nibble 5 in the 2nd record
  expect_error(bad_pol, "polarity nibble 5", 20 + 8);
  // A header line is not unbounded.
  expect_error("% " + std::string(70 * 1024, 'a'), "inside a header line", 0);
}

TEST(Dat, HeaderlessAndHeaderOnlyFiles) {
  // No header lines at all: type and size come first (Metavision's C++ reader does the same).
  EXPECT_EQ(read_memory(make_dat("", 0, 8, {{3, 4, 5, 1}})), std::vector<Event>{make_event(3, 4, 5, 1)});
  // A header and the type/size bytes but no events: an empty stream.
  EXPECT_TRUE(read_memory(make_dat("% Version 2\n", 12, 8, {})).empty());
  // CRLF header lines, keys without `% end`.
  const auto r_bytes = make_dat("% Width 10\r\n% Height 5\r\n", 12, 8, {{1, 9, 4, 1}});
  const auto r = open_dat_memory_reader(std::span(reinterpret_cast<const std::uint8_t*>(r_bytes.data()), r_bytes.size()));
  EXPECT_EQ(r->info().geometry, (Geometry{10, 5}));
  EXPECT_EQ(read_all(*r), std::vector<Event>{make_event(1, 9, 4, 1)});
}

TEST(Dat, CountedRecoveries) {
  // Outside the header's geometry: dropped and counted.
  DecodeStats stats;
  const auto events = read_memory(
      make_dat("% Width 10\n% Height 10\n% end\n", 12, 8, {{1, 9, 9, 1}, {2, 10, 0, 1}, {3, 0, 10, 0}, {4, 5, 5, 0}}),
      &stats);
  EXPECT_EQ(events, (std::vector<Event>{make_event(1, 9, 9, 1), make_event(4, 5, 5, 0)}));
  EXPECT_EQ(stats.out_of_bounds, 2u);
  EXPECT_EQ(stats.words, 4u);
  // A small step back: kept and counted. A drop of more than 2^31: a wrap.
  const auto back = read_memory(make_dat("", 12, 8, {{100, 1, 1, 1}, {90, 1, 1, 1}, {0xF0000000u, 1, 1, 1}, {5, 1, 1, 1}}),
                                &stats);
  ASSERT_EQ(back.size(), 4u);
  EXPECT_EQ(back[1].t, 90);
  EXPECT_EQ(back[3].t, (TimeUs{1} << 32) + 5);
  EXPECT_EQ(stats.time_backwards, 1u);
  EXPECT_EQ(stats.time_wraps, 1u);
}

TEST(Dat, TriggerFilesGoToTheTriggerVector) {
  std::string s = "% Version 2\n% end\n";
  s.push_back(14);
  s.push_back(8);
  put32(s, 100);
  put32(s, 1u | (3u << 26));
  put32(s, 200);
  put32(s, 0u | (3u << 26));
  const auto r = open_dat_memory_reader(std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()));
  std::vector<TriggerEvent> triggers;
  EXPECT_TRUE(read_all(*r, 10, &triggers).empty());
  EXPECT_EQ(triggers, (std::vector<TriggerEvent>{{100, 1, 3}, {200, 0, 3}}));
}

TEST(Dat, RandomBytesNeverCrash) {
  std::mt19937_64 rng(123);
  for (int trial = 0; trial < 3000; ++trial) {
    std::string bytes(rng() % 200, '\0');
    for (auto& c : bytes) c = static_cast<char>(rng());
    if (trial % 3 == 0 && bytes.size() > 2) {  // make the type/size bytes plausible
      bytes[0] = 12;
      bytes[1] = 8;
    }
    try {
      DecodeStats stats;
      const auto events = read_memory(bytes, &stats);
      EXPECT_LE(events.size(), bytes.size() / 8);
    } catch (const FormatError&) {
    }
  }
}

TEST(Dat, MissingFileIsAnIoError) {
  EXPECT_THROW((void)open_dat_reader("/nonexistent/evlink/x.dat"), IoError);
  EXPECT_THROW((void)open_dat_writer("/nonexistent/evlink/x.dat", kEvk4Geometry), IoError);
}

}  // namespace
}  // namespace evlink::io
