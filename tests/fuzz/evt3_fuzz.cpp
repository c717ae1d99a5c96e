// libFuzzer target: EVT 3.0 decoder and encoder (checks in raw_codec_fuzz.hpp).
#include "raw_codec_fuzz.hpp"

#include "evlink/io/evt3.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto in = evlink::fuzz::split_input(data, size, evlink::io::Format::kEvt3);
  evlink::fuzz::check_codec<std::uint16_t>(
      in, [&](bool shift) { return evlink::io::Evt3Decoder(in.geometry, shift); },
      [&] { return evlink::io::Evt3Encoder(in.geometry); });
  return 0;
}
