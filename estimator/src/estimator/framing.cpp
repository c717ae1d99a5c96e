// UART-style character framing (see framing.hpp for the layouts and their sources).
#include "evlink/estimator/framing.hpp"

#include <cstdio>

#include "evlink/core/error.hpp"

namespace evlink::estimator {

namespace {

/// Line position (frame bit index) of payload bit `i` (0 = least significant).
constexpr int data_position(const FrameLayout& layout, int i) noexcept {
  return layout.msb_first ? FrameLayout::first_data_index() + (layout.data_bits - 1 - i)
                          : FrameLayout::first_data_index() + i;
}

}  // namespace

std::array<std::uint8_t, kMaxFrameBits> encode_char(std::uint8_t value, FrameFormat format, int* bit_count) {
  const FrameLayout layout = FrameLayout::of(format);
  if (value >= layout.value_limit()) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "character 0x%02X does not fit the %d data bits of the frame format",
                  static_cast<unsigned>(value), layout.data_bits);
    throw ConfigError("text", buf);
  }
  std::array<std::uint8_t, kMaxFrameBits> bits{};
  bits[0] = 0;
  unsigned parity = 0;
  for (int i = 0; i < layout.data_bits; ++i) {
    const unsigned b = (static_cast<unsigned>(value) >> i) & 1U;
    parity ^= b;
    bits[static_cast<std::size_t>(data_position(layout, i))] = static_cast<std::uint8_t>(b);
  }
  if (layout.even_parity) bits[static_cast<std::size_t>(layout.parity_index())] = static_cast<std::uint8_t>(parity);
  for (int i = 0; i < layout.stop_bits; ++i) bits[static_cast<std::size_t>(layout.first_stop_index() + i)] = 1;
  if (bit_count != nullptr) *bit_count = layout.bits_per_char();
  return bits;
}

std::vector<std::uint8_t> encode_text(std::string_view text, FrameFormat format) {
  const int n = FrameLayout::of(format).bits_per_char();
  std::vector<std::uint8_t> out;
  out.reserve(text.size() * static_cast<std::size_t>(n));
  for (const char ch : text) {
    const auto bits = encode_char(static_cast<std::uint8_t>(ch), format);
    out.insert(out.end(), bits.begin(), bits.begin() + n);
  }
  return out;
}

std::vector<std::uint8_t> encode_message(std::string_view text, FrameFormat format, int lead_idle_bits,
                                         int trail_idle_bits) {
  require(lead_idle_bits >= 0, "lead_idle_bits", "must be >= 0 (bits)");
  require(trail_idle_bits >= 0, "trail_idle_bits", "must be >= 0 (bits)");
  std::vector<std::uint8_t> out(static_cast<std::size_t>(lead_idle_bits), 1);
  const auto frames = encode_text(text, format);
  out.insert(out.end(), frames.begin(), frames.end());
  out.insert(out.end(), static_cast<std::size_t>(trail_idle_bits), 1);
  return out;
}

DecodedChar decode_frame(std::span<const std::uint8_t> bits, FrameFormat format, TimeUs t_start) {
  const FrameLayout layout = FrameLayout::of(format);
  const auto n = static_cast<std::size_t>(layout.bits_per_char());
  if (bits.size() != n) {
    throw ConfigError("bits", "a frame of this format holds " + std::to_string(n) + " bits, got " +
                                  std::to_string(bits.size()));
  }
  DecodedChar out;
  out.t_start = t_start;
  out.bit_count = static_cast<std::uint8_t>(n);
  for (std::size_t i = 0; i < n; ++i) {
    out.bits[i] = bits[i] != 0 ? 1 : 0;
    out.soft[i] = out.bits[i] != 0 ? 1.0F : -1.0F;
  }
  unsigned value = 0;
  unsigned parity = 0;
  for (int i = 0; i < layout.data_bits; ++i) {
    const unsigned b = out.bits[static_cast<std::size_t>(data_position(layout, i))];
    value |= b << i;
    parity ^= b;
  }
  out.value = static_cast<char>(static_cast<unsigned char>(value));
  out.start_ok = out.bits[0] == 0;
  out.parity_ok = !layout.even_parity || out.bits[static_cast<std::size_t>(layout.parity_index())] == parity;
  out.stop_ok = true;
  for (int i = 0; i < layout.stop_bits; ++i) {
    out.stop_ok = out.stop_ok && out.bits[static_cast<std::size_t>(layout.first_stop_index() + i)] == 1;
  }
  out.confidence = 1.0F;
  return out;
}

std::vector<DecodedChar> decode_frames(std::span<const std::uint8_t> bits, FrameFormat format) {
  const auto n = static_cast<std::size_t>(FrameLayout::of(format).bits_per_char());
  std::vector<DecodedChar> out;
  out.reserve(bits.size() / n);
  for (std::size_t i = 0; i + n <= bits.size(); i += n) out.push_back(decode_frame(bits.subspan(i, n), format));
  return out;
}

std::string decode_text(std::span<const std::uint8_t> bits, FrameFormat format) {
  std::string out;
  for (const auto& c : decode_frames(bits, format)) out.push_back(c.value);
  return out;
}

}  // namespace evlink::estimator
