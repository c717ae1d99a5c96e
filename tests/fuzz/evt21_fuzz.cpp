// libFuzzer target: EVT 2.1 decoder and encoder, both byte orders (checks in raw_codec_fuzz.hpp).
#include "raw_codec_fuzz.hpp"

#include "evlink/io/evt21.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto in = evlink::fuzz::split_input(data, size, evlink::io::Format::kEvt21);
  evlink::fuzz::check_codec<std::uint64_t>(
      in, [&](bool shift) { return evlink::io::Evt21Decoder(in.endianness, in.geometry, shift); },
      [&] { return evlink::io::Evt21Encoder(in.endianness, in.geometry); });
  return 0;
}
