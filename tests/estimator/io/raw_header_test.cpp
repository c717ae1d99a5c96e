#include "evlink/io/raw_header.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "evlink/core/error.hpp"
#include "testing/shared_data.hpp"

namespace evlink::io {
namespace {

std::span<const std::uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

RawHeader parse(const std::string& s) { return parse_raw_header(bytes_of(s), "test.raw"); }
RawStreamDescription describe(const std::string& s) { return describe_raw_stream(parse(s), "test.raw"); }

TEST(RawHeader, ParsesModernHeaderUpToEnd) {
  const std::string text =
      "% camera_integrator_name Prophesee\n% format EVT3;height=720;width=1280\n% end\n\x8b\x2d% not header\n";
  const RawHeader h = parse(text);
  EXPECT_TRUE(h.has_end_marker);
  EXPECT_EQ(h.data_offset, text.find('\x8b'));
  EXPECT_EQ(h.entries.at("format"), "EVT3;height=720;width=1280");
  EXPECT_EQ(h.entries.size(), 2u);
  const RawStreamDescription d = describe_raw_stream(h, "test.raw");
  EXPECT_EQ(d.format, Format::kEvt3);
  EXPECT_EQ(d.geometry, (Geometry{1280, 720}));
}

TEST(RawHeader, HeaderEndsAtFirstLineWithoutPercentSpace) {
  // '%' followed by anything but a space is payload (Metavision puts the '%' back).
  const RawHeader h = parse("% evt 3.0\n%x\n");
  EXPECT_FALSE(h.has_end_marker);
  EXPECT_EQ(h.data_offset, 10u);
  EXPECT_EQ(h.entries.at("evt"), "3.0");
  // A lone '%' at the very end of a file is payload too.
  EXPECT_EQ(parse("% evt 3.0\n%").data_offset, 10u);
  // No header at all.
  EXPECT_EQ(parse("\x8b\x2d").data_offset, 0u);
  EXPECT_EQ(parse("").data_offset, 0u);
}

TEST(RawHeader, ValuesAreTokenJoinedAndLastKeyWins) {
  const RawHeader h = parse("% date   2023-03-29\t 16:37:46  \r\n% evt 2.0\n% evt 3.0\n% end\r\n");
  EXPECT_EQ(h.entries.at("date"), "2023-03-29 16:37:46");
  EXPECT_EQ(h.entries.at("evt"), "3.0");
  EXPECT_TRUE(h.has_end_marker);  // "end\r" is the key "end"
}

TEST(RawHeader, UnterminatedLineIsAFormatErrorAtItsOffset) {
  try {
    (void)parse("% format EVT3;height=720;width=1280\n% end");
    FAIL() << "expected FormatError";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.file(), "test.raw");
    EXPECT_EQ(e.offset(), 36u);
  }
}

TEST(RawHeader, PrefixParsingAsksForMoreBytes) {
  const std::string text = "% format EVT2;height=480;width=640\n% end\n\x01\x02\x03\x04";
  const auto all = bytes_of(text);
  for (std::size_t cut = 0; cut < 41; ++cut) {
    EXPECT_FALSE(parse_raw_header_prefix(all.first(cut), "f", true).has_value()) << cut;
  }
  const auto h = parse_raw_header_prefix(all.first(41), "f", true);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->data_offset, 41u);
}

TEST(RawHeader, RejectsEndlessHeader) {
  std::string text;
  while (text.size() <= kMaxRawHeaderBytes) text += "% k v\n";
  EXPECT_THROW((void)parse(text), FormatError);
  EXPECT_THROW((void)parse_raw_header_prefix(bytes_of(text).first(kMaxRawHeaderBytes), "f", true), FormatError);
}

TEST(RawHeader, FormatFallbacks) {
  // Legacy 2020 headers: format from "% evt", geometry from system_ID (Prophesee integrator).
  const auto gen41 = describe("% evt 3.0\n% integrator_name Prophesee\n% system_ID 48\n");
  EXPECT_EQ(gen41.format, Format::kEvt3);
  EXPECT_EQ(gen41.geometry, (Geometry{1280, 720}));
  const auto gen3 = describe("% evt 2.0\n% system_ID 21\n");  // no integrator at all: Prophesee
  EXPECT_EQ(gen3.format, Format::kEvt2);
  EXPECT_EQ(gen3.geometry, (Geometry{640, 480}));
  // system_ID alone decides the format too.
  EXPECT_EQ(describe("% system_ID 49\n").format, Format::kEvt3);
  // A foreign integrator's system_ID means nothing.
  EXPECT_EQ(describe("% evt 3.0\n% integrator_name Acme\n% system_ID 48\n").geometry, (Geometry{}));
  // "% format NAME" + "% geometry WxH".
  const auto g = describe("% format EVT3\n% geometry 1280x720\n");
  EXPECT_EQ(g.geometry, (Geometry{1280, 720}));
  // "% evt" without anything else: accepted here (Metavision refuses) with an unknown geometry.
  const auto bare = describe("% evt 3.0\n");
  EXPECT_EQ(bare.format, Format::kEvt3);
  EXPECT_FALSE(bare.geometry.known());
}

TEST(RawHeader, BadFormatsAreFormatErrors) {
  EXPECT_THROW((void)describe(""), FormatError);
  EXPECT_THROW((void)describe("% date 2020\n% end\n"), FormatError);
  EXPECT_THROW((void)describe("% format FOO;height=1;width=1\n"), FormatError);
  EXPECT_THROW((void)describe("% format HISTO3D;height=720;width=1280\n"), FormatError);
  EXPECT_THROW((void)describe("% evt 4.0\n"), FormatError);
  EXPECT_THROW((void)describe("%format EVT3;height=720;width=1280\n"), FormatError);  // not a header line
  EXPECT_THROW((void)describe("% format EVT3;height=720;width=1280\n% geometry 640x480\n"), FormatError);
  EXPECT_THROW((void)describe("% format EVT3;height=abc;width=1280\n"), FormatError);
  EXPECT_THROW((void)describe("% format EVT3;height=0;width=1280\n"), FormatError);
  EXPECT_THROW((void)describe("% format EVT3;heightwidth\n"), FormatError);
  EXPECT_THROW((void)describe("% format EVT3\n% geometry 1280\n"), FormatError);
  EXPECT_THROW((void)describe("% format EVT21;height=720;width=1280;endianness=big\n"), FormatError);
  try {
    (void)describe("% format EVT9\n");
  } catch (const FormatError& e) {
    EXPECT_EQ(e.file(), "test.raw");
    EXPECT_NE(std::string(e.what()).find("EVT9"), std::string::npos);
  }
}

TEST(RawHeader, Evt21Endianness) {
  EXPECT_EQ(describe("% format EVT21;height=720;width=1280;endianness=legacy\n").evt21_endianness,
            Evt21Endianness::kLegacy);
  EXPECT_EQ(describe("% format EVT21;height=720;width=1280\n% endianness legacy\n").evt21_endianness,
            Evt21Endianness::kLegacy);
  // Prophesee systems older than EVK2_SAPHIR (0x37) stream legacy EVT 2.1.
  EXPECT_EQ(describe("% format EVT21;height=720;width=1280\n% system_ID 49\n").evt21_endianness,
            Evt21Endianness::kLegacy);
  EXPECT_EQ(describe("% format EVT21;height=320;width=320\n% system_ID 64\n").evt21_endianness,
            Evt21Endianness::kLittle);
  EXPECT_EQ(describe("% format EVT21;height=720;width=1280\n% integrator_name Acme\n% system_ID 49\n")
                .evt21_endianness,
            Evt21Endianness::kLittle);
  EXPECT_EQ(describe("% evt 2.1\n% system_ID 49\n").format, Format::kEvt21);
}

TEST(RawHeader, WrittenHeaderParsesBackAndIsSorted) {
  for (const Format f : {Format::kEvt3, Format::kEvt2, Format::kEvt21}) {
    const Geometry g{640, 480};
    const std::string text = format_raw_header(f, g);
    const RawHeader h = parse(text);
    EXPECT_TRUE(h.has_end_marker);
    EXPECT_EQ(h.data_offset, text.size());
    const RawStreamDescription d = describe_raw_stream(h, "w");
    EXPECT_EQ(d.format, f);
    EXPECT_EQ(d.geometry, g);
    if (f == Format::kEvt21) {
      EXPECT_EQ(d.evt21_endianness, Evt21Endianness::kLegacy);
    }
    EXPECT_EQ(h.entries.at("geometry"), "640x480");
    // Keys in ASCII order before "% end", as Metavision writes them.
    std::vector<std::string> keys;
    for (std::size_t pos = 0; pos < text.size();) {
      const std::size_t nl = text.find('\n', pos);
      keys.push_back(text.substr(pos + 2, std::min(text.find(' ', pos + 2), nl) - pos - 2));
      pos = nl + 1;
    }
    ASSERT_EQ(keys.back(), "end");
    keys.pop_back();
    EXPECT_TRUE(std::is_sorted(keys.begin(), keys.end()));
  }
  EXPECT_NE(format_raw_header(Format::kEvt3, kEvk4Geometry).find("% format EVT3;height=720;width=1280\n"),
            std::string::npos);
  EXPECT_NE(format_raw_header(Format::kEvt3, kEvk4Geometry).find("% evt 3.0\n"), std::string::npos);
  EXPECT_THROW((void)format_raw_header(Format::kDat, kEvk4Geometry), Error);
  EXPECT_THROW((void)format_raw_header(Format::kEvt3, Geometry{}), Error);
}

struct RealHeader {
  const char* file;
  Format format;
  Geometry geometry;
  std::uint64_t data_offset;
  bool has_end;
};

class RealHeaders : public ::testing::TestWithParam<RealHeader> {};

TEST_P(RealHeaders, MatchReference) {
  const RealHeader& r = GetParam();
  EVLINK_REQUIRE_SHARED(path, std::string("prophesee/") + r.file);
  const std::string data = evlink::testing::read_file(path);
  const RawHeader h = parse_raw_header(bytes_of(data), path.string());
  EXPECT_EQ(h.data_offset, r.data_offset);
  EXPECT_EQ(h.has_end_marker, r.has_end);
  const RawStreamDescription d = describe_raw_stream(h, path.string());
  EXPECT_EQ(d.format, r.format);
  EXPECT_EQ(d.geometry, r.geometry);
}

INSTANTIATE_TEST_SUITE_P(
    Prophesee, RealHeaders,
    ::testing::Values(RealHeader{"expelliarmus_evt3_sample.raw", Format::kEvt3, {1280, 720}, 166, false},
                      RealHeader{"ecc_evt3_trigger.raw", Format::kEvt3, {1280, 720}, 42, true},
                      RealHeader{"faery_evt2.raw", Format::kEvt2, {640, 480}, 166, false},
                      RealHeader{"expelliarmus_evt2_sample.raw", Format::kEvt2, {640, 480}, 164, false}));

}  // namespace
}  // namespace evlink::io
