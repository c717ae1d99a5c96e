// libFuzzer target: the DAT reader on arbitrary bytes. Any input must either decode or throw
// evlink::FormatError; decoded events must respect the stream's geometry.
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "evlink/core/error.hpp"
#include "evlink/io/dat.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto reader = evlink::io::open_dat_memory_reader(std::span(data, size), "fuzz.dat");
    const evlink::Geometry g = reader->info().geometry;
    std::vector<evlink::Event> buf(97);
    std::vector<evlink::TriggerEvent> triggers;
    std::size_t total = 0;
    while (const std::size_t n = reader->read(buf, &triggers)) {
      for (std::size_t i = 0; i < n; ++i) {
        if (g.known() && !g.contains(buf[i].x, buf[i].y)) std::abort();
        if (buf[i].p != 0 && buf[i].p != 1) std::abort();
      }
      total += n;
    }
    if ((total + triggers.size()) * 8 > size) std::abort();
  } catch (const evlink::FormatError&) {
  }
  return 0;
}
