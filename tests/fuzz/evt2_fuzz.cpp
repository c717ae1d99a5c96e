// libFuzzer target: EVT 2.0 decoder and encoder (checks in raw_codec_fuzz.hpp).
#include "raw_codec_fuzz.hpp"

#include "evlink/io/evt2.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto in = evlink::fuzz::split_input(data, size, evlink::io::Format::kEvt2);
  evlink::fuzz::check_codec<std::uint32_t>(
      in, [&](bool shift) { return evlink::io::Evt2Decoder(in.geometry, shift); },
      [&] { return evlink::io::Evt2Encoder(in.geometry); });
  return 0;
}
