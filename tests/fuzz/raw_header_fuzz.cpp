// libFuzzer target for the RAW header parser. Checks, beyond "no crash": only FormatError is
// thrown; the payload offset lies inside the input; parsing a prefix (more bytes to follow)
// either asks for more or agrees with parsing the whole input; a header written by
// format_raw_header() for a fuzzer-chosen geometry reads back as written.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "evlink/core/error.hpp"
#include "evlink/io/raw_header.hpp"

using evlink::io::RawHeader;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  std::optional<RawHeader> whole;
  try {
    whole = evlink::io::parse_raw_header(bytes, "fuzz.raw");
    if (whole->data_offset > size) __builtin_trap();
    try {
      (void)evlink::io::describe_raw_stream(*whole, "fuzz.raw");
    } catch (const evlink::FormatError&) {
    }
  } catch (const evlink::FormatError& e) {
    if (e.offset() > size) __builtin_trap();
  }

  if (size > 0) {
    const std::size_t cut = data[0] % (size + 1);
    try {
      const auto prefix = evlink::io::parse_raw_header_prefix(bytes.first(cut), "fuzz.raw", true);
      if (prefix && (!whole || prefix->entries != whole->entries || prefix->data_offset != whole->data_offset ||
                     prefix->has_end_marker != whole->has_end_marker)) {
        __builtin_trap();
      }
    } catch (const evlink::FormatError&) {
      // With more bytes to come, only an over-long header is an error.
      if (cut < evlink::io::kMaxRawHeaderBytes) __builtin_trap();
    }
  }

  if (size >= 5) {
    static constexpr evlink::io::Format kFormats[] = {evlink::io::Format::kEvt3, evlink::io::Format::kEvt2,
                                                      evlink::io::Format::kEvt21};
    const evlink::io::Format f = kFormats[data[0] % 3];
    const evlink::Geometry g{static_cast<std::uint16_t>(1 + (data[1] | (data[2] << 8)) % 2048),
                             static_cast<std::uint16_t>(1 + (data[3] | (data[4] << 8)) % 2048)};
    const std::string text = evlink::io::format_raw_header(f, g);
    const auto text_bytes = std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
    const auto d = evlink::io::describe_raw_stream(evlink::io::parse_raw_header(text_bytes, "w"), "w");
    if (d.format != f || d.geometry != g) __builtin_trap();
  }
  return 0;
}
