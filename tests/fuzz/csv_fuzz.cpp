// libFuzzer target: the CSV event reader and the pooled `t_us,p` parser on arbitrary text. Any
// input must either parse or throw evlink::FormatError; parsed events must be time-sorted and,
// for the pooled parser, the result must not depend on how the text is split into chunks.
#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "evlink/core/error.hpp"
#include "evlink/io/csv.hpp"
#include "evlink/io/pooled_csv.hpp"

namespace {

void fuzz_events(std::string_view text) {
  try {
    const auto reader = evlink::io::open_csv_memory_reader(text, "fuzz.csv");
    const evlink::Geometry g = reader->info().geometry;
    std::vector<evlink::Event> buf(61);
    evlink::TimeUs last = 0;
    while (const std::size_t n = reader->read(buf)) {
      for (std::size_t i = 0; i < n; ++i) {
        if (buf[i].t < last || (g.known() && !g.contains(buf[i].x, buf[i].y))) std::abort();
        last = buf[i].t;
      }
    }
  } catch (const evlink::FormatError&) {
  }
}

void fuzz_pooled(std::string_view text) {
  std::vector<evlink::io::PooledEvent> whole;
  bool whole_ok = true;
  try {
    whole = evlink::io::parse_pooled_csv(text, "fuzz.csv");
  } catch (const evlink::FormatError&) {
    whole_ok = false;
  }
  // The same text fed in chunks of a size taken from the input.
  const std::size_t step = text.empty() ? 1 : 1 + static_cast<unsigned char>(text[0]) % 17;
  std::vector<evlink::io::PooledEvent> chunked;
  bool chunked_ok = true;
  try {
    evlink::io::PooledCsvParser parser("fuzz.csv");
    for (std::size_t i = 0; i < text.size(); i += step) parser.feed(text.substr(i, step), chunked);
    parser.finish();
  } catch (const evlink::FormatError&) {
    chunked_ok = false;
  }
  if (whole_ok != chunked_ok || (whole_ok && whole != chunked)) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  fuzz_events(text);
  fuzz_pooled(text);
  return 0;
}
