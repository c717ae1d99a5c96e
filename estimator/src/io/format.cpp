#include "evlink/io/event_stream.hpp"

namespace evlink::io {

const char* format_name(Format f) noexcept {
  switch (f) {
    case Format::kEvt3: return "evt3";
    case Format::kEvt2: return "evt2";
    case Format::kEvt21: return "evt21";
    case Format::kDat: return "dat";
    case Format::kCsv: return "csv";
    case Format::kHdf5: return "hdf5";
  }
  return "unknown";
}

}  // namespace evlink::io
