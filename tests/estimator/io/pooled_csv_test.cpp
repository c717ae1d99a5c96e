#include "evlink/io/pooled_csv.hpp"

#include <gtest/gtest.h>

#include <random>

#include "evlink/core/error.hpp"
#include "testing/shared_data.hpp"

namespace evlink::io {
namespace {

void expect_error(std::string_view text, std::uint64_t line, const std::string& needle) {
  try {
    (void)parse_pooled_csv(text, "beacon.csv");
    ADD_FAILURE() << "no error for: " << text;
  } catch (const FormatError& e) {
    EXPECT_EQ(e.offset(), line) << e.what();
    EXPECT_EQ(e.file(), "beacon.csv");
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(PooledCsv, ParsesCommentsHeaderAndBothPolarityConventions) {
  const std::string text =
      "# t_us,p  (pooled over the beacon)\n"
      "t_us,p\r\n"
      "98,-1\n"
      "98,+1\n"
      "\n"
      "# a comment between events\n"
      "100, 1\r\n"
      "120,0\n"
      "  130 ,\t-1\n";
  const std::vector<PooledEvent> expected = {{98, -1}, {98, 1}, {100, 1}, {120, -1}, {130, -1}};
  EXPECT_EQ(parse_pooled_csv(text, "beacon.csv"), expected);
  EXPECT_EQ(parse_pooled_csv("t,p\n5,1\n", ""), (std::vector<PooledEvent>{{5, 1}}));
  EXPECT_TRUE(parse_pooled_csv("", "").empty());
  EXPECT_TRUE(parse_pooled_csv("# only a comment\n", "").empty());
}

TEST(PooledCsv, ChunkedFeedingEqualsWholeParsing) {
  std::string text = "# comment\nt_us,p\n";
  std::mt19937_64 rng(3);
  TimeUs t = 0;
  for (int i = 0; i < 500; ++i) {
    t += static_cast<TimeUs>(rng() % 50);
    text += std::to_string(t) + "," + ((rng() % 2) != 0 ? "1" : "-1") + ((i % 7 == 0) ? "\r\n" : "\n");
  }
  const auto whole = parse_pooled_csv(text, "");
  ASSERT_EQ(whole.size(), 500u);
  for (const std::size_t step : {1u, 2u, 3u, 7u, 64u, 1000u}) {
    PooledCsvParser parser("chunks");
    std::vector<PooledEvent> out;
    for (std::size_t i = 0; i < text.size(); i += step) parser.feed(std::string_view(text).substr(i, step), out);
    parser.finish();
    EXPECT_EQ(out, whole) << "step " << step;
    EXPECT_EQ(parser.lines(), 502u);
  }
}

TEST(PooledCsv, ErrorsNameTheLine) {
  expect_error("t_us,p\n5,1\n4,1\n", 3, "time goes backwards");
  expect_error("t_us,p\n5,2\n", 2, "polarity '2'");
  expect_error("5\n", 1, "expected 't_us,p'");
  expect_error("5,1,3\n", 1, "wrong field count");
  expect_error("-5,1\n", 1, "negative time");
  expect_error("5.5,1\n", 1, "not a decimal integer");
  expect_error("5,1\nt_us,p\n", 2, "not a decimal integer");
  expect_error("5,1\n6,1", 2, "no newline");
  expect_error(std::string(70 * 1024, '1'), 1, "line longer");
}

TEST(PooledCsv, TruncationIsAPrefixOrAnError) {
  const std::string text = "# c\nt_us,p\n10,1\n200,-1\n3000,1\n";
  const auto full = parse_pooled_csv(text, "");
  for (std::size_t cut = 0; cut <= text.size(); ++cut) {
    try {
      const auto part = parse_pooled_csv(std::string_view(text).substr(0, cut), "");
      ASSERT_LE(part.size(), full.size());
      EXPECT_TRUE(std::equal(part.begin(), part.end(), full.begin())) << "cut " << cut;
    } catch (const FormatError&) {
    }
  }
}

TEST(PooledCsv, RealBeaconRecordings) {
  struct Ref {
    const char* file;
    std::size_t count;
    TimeUs first_max, last_min, last_max;
  };
  const Ref refs[] = {{"wang2022/504hz_100m.csv.gz", 1'504'474, 30'100'000, 47'000'000, 47'200'000},
                      {"wang2022/3125hz_30m.csv.gz", 1'107'543, 100'000, 3'600'000, 3'700'000}};
  for (const Ref& ref : refs) {
    EVLINK_REQUIRE_SHARED(path, ref.file);
    const auto events = parse_pooled_csv(testing::read_file(path), path.string());
    ASSERT_EQ(events.size(), ref.count) << ref.file;
    EXPECT_LE(events.front().t, ref.first_max);
    EXPECT_GE(events.back().t, ref.last_min);
    EXPECT_LE(events.back().t, ref.last_max);
    std::size_t on = 0;
    for (std::size_t i = 0; i < events.size(); ++i) {
      ASSERT_TRUE(events[i].polarity == 1 || events[i].polarity == -1);
      if (i > 0) {
        ASSERT_GE(events[i].t, events[i - 1].t);
      }
      on += events[i].polarity > 0 ? 1 : 0;
    }
    EXPECT_GT(on, 0u);
    EXPECT_LT(on, events.size());
  }
}

}  // namespace
}  // namespace evlink::io
