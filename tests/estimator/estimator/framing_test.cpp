// UART framing: layouts, known frames, text <-> bits round trips and the framing checks.
#include "evlink/estimator/framing.hpp"

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "evlink/core/error.hpp"

namespace evlink::estimator {
namespace {

std::string bits_string(const std::vector<std::uint8_t>& bits) {
  std::string s;
  for (const auto b : bits) s.push_back(b != 0 ? '1' : '0');
  return s;
}

std::vector<std::uint8_t> frame_of(char c, FrameFormat f) {
  int n = 0;
  const auto bits = encode_char(static_cast<std::uint8_t>(c), f, &n);
  return {bits.begin(), bits.begin() + n};
}

TEST(FramingLayout, BitPositions) {
  constexpr auto wang = FrameLayout::of(FrameFormat::kUart7E2MsbFirst);
  static_assert(wang.bits_per_char() == 11 && wang.parity_index() == 8 && wang.first_stop_index() == 9);
  static_assert(wang.longest_high_run() == 10 && wang.value_limit() == 128);
  constexpr auto uart = FrameLayout::of(FrameFormat::kUart8N1LsbFirst);
  static_assert(uart.bits_per_char() == 10 && uart.parity_index() == -1 && uart.first_stop_index() == 9);
  static_assert(uart.longest_high_run() == 9 && uart.value_limit() == 256);
  static_assert(kMaxFrameBits >= wang.bits_per_char() && kMaxFrameBits >= uart.bits_per_char());
}

TEST(FramingEncode, KnownFramesWang7E2) {
  // 'S' = 0x53 = 1010011: even parity of four ones is 0.
  EXPECT_EQ(bits_string(frame_of('S', FrameFormat::kUart7E2MsbFirst)), "01010011011");
  // ' ' = 0x20 = 0100000: one 1, parity 1.
  EXPECT_EQ(bits_string(frame_of(' ', FrameFormat::kUart7E2MsbFirst)), "00100000111");
  // '\n' = 0x0A = 0001010.
  EXPECT_EQ(bits_string(frame_of('\n', FrameFormat::kUart7E2MsbFirst)), "00001010011");
}

TEST(FramingEncode, KnownFramesUart8N1) {
  // 'A' = 0x41 = 01000001, sent least significant bit first, no parity, one stop bit.
  EXPECT_EQ(bits_string(frame_of('A', FrameFormat::kUart8N1LsbFirst)), "0100000101");
  EXPECT_EQ(bits_string(frame_of('\xFF', FrameFormat::kUart8N1LsbFirst)), "0111111111");
}

TEST(FramingEncode, TextIsFramesBackToBack) {
  const auto bits = encode_text("Hi", FrameFormat::kUart7E2MsbFirst);
  ASSERT_EQ(bits.size(), 22U);
  EXPECT_EQ(bits_string(bits), bits_string(frame_of('H', FrameFormat::kUart7E2MsbFirst)) +
                                   bits_string(frame_of('i', FrameFormat::kUart7E2MsbFirst)));
  EXPECT_TRUE(encode_text("", FrameFormat::kUart8N1LsbFirst).empty());
}

TEST(FramingEncode, MessageHasIdleHighAround) {
  const auto bits = encode_message("ok", FrameFormat::kUart7E2MsbFirst, 13, 5);
  ASSERT_EQ(bits.size(), 13U + 22U + 5U);
  for (std::size_t i = 0; i < 13; ++i) EXPECT_EQ(bits[i], 1);
  for (std::size_t i = bits.size() - 5; i < bits.size(); ++i) EXPECT_EQ(bits[i], 1);
  EXPECT_EQ(bits[13], 0);  // start bit of 'o'
  EXPECT_THROW((void)encode_message("x", FrameFormat::kUart7E2MsbFirst, -1, 0), ConfigError);
}

TEST(FramingEncode, SevenBitFormatRejectsHighCharacters) {
  try {
    (void)encode_text("caf\xC3\xA9", FrameFormat::kUart7E2MsbFirst);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "text");
    EXPECT_NE(std::string(e.what()).find("7 data bits"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW((void)encode_text("caf\xC3\xA9", FrameFormat::kUart8N1LsbFirst));
}

TEST(FramingDecode, WrongFrameLengthNamesTheField) {
  const std::vector<std::uint8_t> bits(10, 1);
  try {
    (void)decode_frame(bits, FrameFormat::kUart7E2MsbFirst);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "bits");
  }
  EXPECT_NO_THROW((void)decode_frame(bits, FrameFormat::kUart8N1LsbFirst));
}

TEST(FramingDecode, TrailingPartialFrameIsIgnored) {
  auto bits = encode_text("abc", FrameFormat::kUart7E2MsbFirst);
  bits.resize(bits.size() - 3);
  EXPECT_EQ(decode_text(bits, FrameFormat::kUart7E2MsbFirst), "ab");
}

TEST(FramingDecode, KeepsTimeAndBits) {
  const auto bits = frame_of('e', FrameFormat::kUart7E2MsbFirst);
  const DecodedChar c = decode_frame(bits, FrameFormat::kUart7E2MsbFirst, 123456);
  EXPECT_EQ(c.value, 'e');
  EXPECT_EQ(c.t_start, 123456);
  EXPECT_EQ(c.bit_count, 11);
  EXPECT_TRUE(c.ok());
  EXPECT_FALSE(c.corrected);
  for (std::size_t i = 0; i < bits.size(); ++i) {
    EXPECT_EQ(c.bits[i], bits[i]);
    EXPECT_EQ(c.soft[i], bits[i] != 0 ? 1.0F : -1.0F);
  }
}

// Property: every text survives encode -> decode, and every frame passes its checks.
TEST(FramingProperty, RoundTripRandomTexts) {
  std::mt19937_64 rng(20240611);
  for (const FrameFormat f : {FrameFormat::kUart7E2MsbFirst, FrameFormat::kUart8N1LsbFirst}) {
    const unsigned limit = FrameLayout::of(f).value_limit();
    std::uniform_int_distribution<unsigned> ch(0, limit - 1);
    std::uniform_int_distribution<int> len(0, 40);
    for (int trial = 0; trial < 1000; ++trial) {
      std::string s(static_cast<std::size_t>(len(rng)), '\0');
      for (auto& c : s) c = static_cast<char>(static_cast<unsigned char>(ch(rng)));
      const auto bits = encode_text(s, f);
      ASSERT_EQ(bits.size(), s.size() * static_cast<std::size_t>(FrameLayout::of(f).bits_per_char()));
      ASSERT_EQ(decode_text(bits, f), s) << "trial " << trial;
      for (const auto& c : decode_frames(bits, f)) ASSERT_TRUE(c.ok());
    }
  }
}

// Property: with even parity, flipping any one payload or parity bit is detected; a flipped start
// or stop bit is reported by its own flag.
TEST(FramingProperty, SingleBitErrorsAreDetected) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<unsigned> ch(0, 127);
  const FrameLayout layout = FrameLayout::of(FrameFormat::kUart7E2MsbFirst);
  for (int trial = 0; trial < 1000; ++trial) {
    const char c = static_cast<char>(ch(rng));
    const auto good = frame_of(c, FrameFormat::kUart7E2MsbFirst);
    for (int i = 0; i < layout.bits_per_char(); ++i) {
      auto bad = good;
      bad[static_cast<std::size_t>(i)] ^= 1U;
      const DecodedChar d = decode_frame(bad, FrameFormat::kUart7E2MsbFirst);
      ASSERT_FALSE(d.ok()) << "trial " << trial << " bit " << i;
      ASSERT_EQ(d.start_ok, i != 0);
      ASSERT_EQ(d.parity_ok, i == 0 || i >= layout.first_stop_index());
      ASSERT_EQ(d.stop_ok, i < layout.first_stop_index());
    }
  }
}

}  // namespace
}  // namespace evlink::estimator
