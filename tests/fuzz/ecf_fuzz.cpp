// libFuzzer target: the ECF decoder on arbitrary bytes. Any input must either decode to exactly
// the header's event count or throw evlink::FormatError; what decodes must survive re-encoding
// in every layout unchanged (the encoder accepts everything the decoder can produce).
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "evlink/core/error.hpp"
#include "evlink/io/ecf.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using evlink::io::EcfMode;
  const std::span<const std::uint8_t> buf(data, size);
  std::vector<evlink::Event> events;
  try {
    evlink::io::ecf_decode(buf, events, "fuzz.ecf", 0);
  } catch (const evlink::FormatError&) {
    if (!events.empty()) std::abort();
    return 0;
  }
  if (events.size() != evlink::io::ecf_read_header(buf, "fuzz.ecf", 0).events) std::abort();
  if (!evlink::is_time_sorted(events)) std::abort();
  for (const EcfMode mode : {EcfMode::kYsXsPsPacked, EcfMode::kXsPsPacked, EcfMode::kMaskedXs}) {
    std::vector<evlink::Event> again;
    evlink::io::ecf_decode(evlink::io::ecf_encode(events, mode), again, "re.ecf", 0);
    if (again != events) std::abort();
  }
  return 0;
}
