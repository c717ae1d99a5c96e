#include "evlink/io/raw_header.hpp"

#include <algorithm>
#include <charconv>
#include <cstring>

#include "evlink/core/error.hpp"

namespace evlink::io {

namespace {

constexpr const char* kPropheseeIntegrator = "Prophesee";

// Metavision's device_system_id.h: the systems whose recordings carry no "% format" line.
// 0x37 (EVK2_SAPHIR) is the first system whose EVT 2.1 output is little-endian.
constexpr long kSystemEvk2Saphir = 0x37;

struct SystemEntry {
  long id;
  Format format;
  Geometry geometry;
};

// Prophesee system IDs (device_system_id.h) and the stream each one records, as in Metavision's
// psee_raw_file_header.cpp. 0x80 is the "EVK proxy" flag of embedded boards.
constexpr SystemEntry kSystems[] = {
    {0x15, Format::kEvt2, {640, 480}},   // CCAM3_GEN3
    {0x1C, Format::kEvt2, {640, 480}},   // CCAM3_GEN31
    {0x1A, Format::kEvt2, {1280, 720}},  // CCAM3_GEN4
    {0x17, Format::kEvt2, {640, 480}},   // CCAM4_GEN3
    {0x97, Format::kEvt2, {640, 480}},   // CCAM4_GEN3_EVK
    {0x19, Format::kEvt2, {640, 480}},   // CCAM4_GEN3_REV_B
    {0x99, Format::kEvt2, {640, 480}},   // CCAM4_GEN3_REV_B_EVK
    {0x1D, Format::kEvt2, {640, 480}},   // CCAM4_GEN3_REV_B_EVK_BRIDGE
    {0x23, Format::kEvt2, {640, 480}},   // CCAM5_GEN31
    {0x1E, Format::kEvt3, {1280, 720}},  // CCAM5_GEN4
    {0x2E, Format::kEvt3, {1280, 720}},  // CCAM5_GEN4_FIXED_FRAME
    {0x21, Format::kEvt2, {640, 480}},   // VISIONCAM_GEN3
    {0xA1, Format::kEvt2, {640, 480}},   // VISIONCAM_GEN3_EVK
    {0x22, Format::kEvt2, {640, 480}},   // VISIONCAM_GEN31
    {0xA2, Format::kEvt2, {640, 480}},   // VISIONCAM_GEN31_EVK
    {0x29, Format::kEvt2, {640, 480}},   // EVK2_GEN31
    {0x1F, Format::kEvt2, {1280, 720}},  // EVK2_GEN4
    {0x27, Format::kEvt2, {1280, 720}},  // EVK2_GEN41
    {0x28, Format::kEvt3, {640, 480}},   // EVK3_GEN31_EVT3
    {0x30, Format::kEvt3, {1280, 720}},  // EVK3_GEN41
    {0x31, Format::kEvt3, {1280, 720}},  // EVK3_IMX636 (EVK4 reports this one)
    {0x32, Format::kEvt3, {1280, 720}},  // EVK2_IMX636
};

bool is_space(std::uint8_t c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Splits a header line into its first token and the remaining tokens joined by single spaces.
void split_line(std::span<const std::uint8_t> line, std::string& key, std::string& value) {
  key.clear();
  value.clear();
  std::size_t i = 0;
  const std::size_t n = line.size();
  while (i < n && is_space(line[i])) ++i;
  while (i < n && !is_space(line[i])) key.push_back(static_cast<char>(line[i++]));
  while (i < n) {
    while (i < n && is_space(line[i])) ++i;
    if (i == n) break;
    if (!value.empty()) value.push_back(' ');
    while (i < n && !is_space(line[i])) value.push_back(static_cast<char>(line[i++]));
  }
}

std::string field(const RawHeader& h, const std::string& key) {
  const auto it = h.entries.find(key);
  return it == h.entries.end() ? std::string() : it->second;
}

// A header number: decimal, or hexadecimal with a 0x prefix (Metavision reads system IDs with
// strtoul base 0). Returns nullopt for anything else, including trailing garbage.
std::optional<long> parse_number(const std::string& s) {
  int base = 10;
  std::size_t start = 0;
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
    base = 16;
    start = 2;
  }
  long v = 0;
  const char* first = s.data() + start;
  const char* last = s.data() + s.size();
  const auto res = std::from_chars(first, last, v, base);
  if (first == last || res.ec != std::errc() || res.ptr != last) return std::nullopt;
  return v;
}

std::uint16_t parse_dimension(const std::string& s, const std::string& file, const char* what) {
  const auto v = parse_number(s);
  if (!v || *v <= 0 || *v > 0xFFFF) {
    throw FormatError(file, 0, std::string("invalid ") + what + " '" + s + "' in RAW header");
  }
  return static_cast<std::uint16_t>(*v);
}

struct FormatString {
  std::string name;
  std::map<std::string, std::string> options;
};

// "NAME;key=value;key=value" (Metavision StreamFormat).
FormatString parse_format_string(const std::string& s, const std::string& file) {
  FormatString f;
  std::size_t pos = s.find(';');
  f.name = s.substr(0, pos);
  while (pos != std::string::npos) {
    const std::size_t next = s.find(';', pos + 1);
    const std::string item = s.substr(pos + 1, next == std::string::npos ? std::string::npos : next - pos - 1);
    pos = next;
    if (item.empty()) continue;
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw FormatError(file, 0, "malformed option '" + item + "' in '% format " + s + "'");
    }
    f.options[item.substr(0, eq)] = item.substr(eq + 1);
  }
  return f;
}

Format format_from_name(const std::string& name, const std::string& file) {
  if (name == "EVT3") return Format::kEvt3;
  if (name == "EVT2") return Format::kEvt2;
  if (name == "EVT21") return Format::kEvt21;
  if (name == "HISTO3D" || name == "DIFF3D" || name == "AER-8b" || name == "AER-4b" || name == "EVT4" ||
      name.rfind("MTR", 0) == 0) {
    throw FormatError(file, 0, "RAW event format '" + name + "' is not supported (evlink reads EVT2, EVT21, EVT3)");
  }
  throw FormatError(file, 0, "unknown RAW event format '" + name + "' (expected EVT2, EVT21 or EVT3)");
}

std::optional<Format> format_from_legacy_evt(const std::string& evt) {
  if (evt == "3.0") return Format::kEvt3;
  if (evt == "2.0") return Format::kEvt2;
  if (evt == "2.1") return Format::kEvt21;
  return std::nullopt;
}

Evt21Endianness parse_endianness(const std::string& s, const std::string& file) {
  if (s == "legacy") return Evt21Endianness::kLegacy;
  if (s == "little") return Evt21Endianness::kLittle;
  throw FormatError(file, 0, "unknown EVT21 endianness '" + s + "' (expected legacy or little)");
}

const char* format_upper_name(Format f) {
  switch (f) {
    case Format::kEvt3: return "EVT3";
    case Format::kEvt2: return "EVT2";
    case Format::kEvt21: return "EVT21";
    default: return nullptr;
  }
}

}  // namespace

std::optional<RawHeader> parse_raw_header_prefix(std::span<const std::uint8_t> bytes, const std::string& file,
                                                 bool more_follows) {
  RawHeader h;
  std::string key;
  std::string value;
  std::size_t pos = 0;
  const std::size_t n = bytes.size();
  const auto need_more = [&]() -> std::optional<RawHeader> {
    if (n >= kMaxRawHeaderBytes) {
      throw FormatError(file, pos, "RAW header longer than " + std::to_string(kMaxRawHeaderBytes) + " bytes");
    }
    return std::nullopt;
  };
  for (;;) {
    if (pos >= n) {
      if (more_follows) return need_more();
      break;
    }
    if (bytes[pos] != '%') break;
    if (pos + 1 >= n) {
      if (more_follows) return need_more();
      break;  // a lone '%' at the end of the file is payload, as Metavision reads it
    }
    if (bytes[pos + 1] != ' ') break;
    const auto* begin = bytes.data() + pos;
    const auto* nl = static_cast<const std::uint8_t*>(std::memchr(begin, '\n', n - pos));
    if (nl == nullptr) {
      if (more_follows) return need_more();
      throw FormatError(file, pos, "RAW header line not terminated by a newline (file truncated?)");
    }
    const std::size_t line_end = static_cast<std::size_t>(nl - bytes.data());
    split_line(bytes.subspan(pos + 2, line_end - pos - 2), key, value);
    pos = line_end + 1;
    if (pos > kMaxRawHeaderBytes) {
      throw FormatError(file, line_end, "RAW header longer than " + std::to_string(kMaxRawHeaderBytes) + " bytes");
    }
    if (key == "end") {
      h.has_end_marker = true;
      break;
    }
    if (!key.empty()) h.entries[key] = value;
  }
  h.data_offset = pos;
  return h;
}

RawHeader parse_raw_header(std::span<const std::uint8_t> bytes, const std::string& file) {
  return *parse_raw_header_prefix(bytes, file, false);
}

RawStreamDescription describe_raw_stream(const RawHeader& header, const std::string& file) {
  // Integrators: pre-4.0 files have a single integrator_name; files with none are Prophesee's.
  std::string camera = field(header, "camera_integrator_name");
  std::string plugin = field(header, "plugin_integrator_name");
  if (camera.empty() && plugin.empty()) camera = plugin = field(header, "integrator_name");
  if (camera.empty() && plugin.empty()) camera = plugin = kPropheseeIntegrator;
  const bool prophesee = camera == kPropheseeIntegrator && plugin == kPropheseeIntegrator;

  const auto system_id = parse_number(field(header, "system_ID"));
  const SystemEntry* system = nullptr;
  if (prophesee && system_id) {
    for (const auto& s : kSystems) {
      if (s.id == *system_id) system = &s;
    }
  }

  RawStreamDescription d;
  std::optional<std::uint16_t> width;
  std::optional<std::uint16_t> height;
  std::optional<Evt21Endianness> endianness;

  const std::string format_value = field(header, "format");
  if (!format_value.empty()) {
    const FormatString f = parse_format_string(format_value, file);
    d.format = format_from_name(f.name, file);
    for (const auto& [k, v] : f.options) {
      if (k == "width") width = parse_dimension(v, file, "width");
      else if (k == "height") height = parse_dimension(v, file, "height");
      else if (k == "endianness") endianness = parse_endianness(v, file);
    }
  } else {
    const std::string evt = field(header, "evt");
    const auto legacy = format_from_legacy_evt(evt);
    if (legacy) {
      d.format = *legacy;
    } else if (system != nullptr) {
      d.format = system->format;
    } else if (!evt.empty()) {
      throw FormatError(file, 0, "unknown '% evt " + evt + "' in RAW header (expected 2.0, 2.1 or 3.0)");
    } else {
      throw FormatError(file, 0, "RAW header has no '% format' (nor '% evt' or a known system_ID)");
    }
  }

  const std::string geometry = field(header, "geometry");
  if (!geometry.empty()) {
    const std::size_t x = geometry.find('x');
    if (x == std::string::npos) throw FormatError(file, 0, "invalid '% geometry " + geometry + "' (expected WxH)");
    const std::uint16_t w = parse_dimension(geometry.substr(0, x), file, "geometry width");
    const std::uint16_t hh = parse_dimension(geometry.substr(x + 1), file, "geometry height");
    if ((width && *width != w) || (height && *height != hh)) {
      throw FormatError(file, 0, "'% geometry " + geometry + "' contradicts '% format " + format_value + "'");
    }
    width = w;
    height = hh;
  }
  if (width && height) {
    d.geometry = Geometry{*width, *height};
  } else if (system != nullptr) {
    d.geometry = system->geometry;
  }

  if (d.format == Format::kEvt21) {
    if (!endianness) {
      const std::string e = field(header, "endianness");
      if (!e.empty()) {
        endianness = parse_endianness(e, file);
      } else if (prophesee && system_id && *system_id > 0 && *system_id < kSystemEvk2Saphir) {
        endianness = Evt21Endianness::kLegacy;
      }
    }
    d.evt21_endianness = endianness.value_or(Evt21Endianness::kLittle);
  }
  return d;
}

std::string format_raw_header(Format format, Geometry geometry) {
  const char* name = format_upper_name(format);
  if (name == nullptr) {
    throw Error(std::string("format_raw_header: ") + format_name(format) + " is not a RAW event format");
  }
  if (!geometry.known()) throw Error("format_raw_header: the geometry must be known to write a RAW file");
  const std::string w = std::to_string(geometry.width);
  const std::string h = std::to_string(geometry.height);
  std::string s = "% camera_integrator_name Prophesee\n";
  if (format == Format::kEvt21) {
    s += "% endianness legacy\n";
    s += "% format EVT21;height=" + h + ";width=" + w + ";endianness=legacy\n";
  } else {
    s += format == Format::kEvt3 ? "% evt 3.0\n" : "% evt 2.0\n";
    s += std::string("% format ") + name + ";height=" + h + ";width=" + w + "\n";
  }
  s += "% geometry " + w + "x" + h + "\n";
  s += "% plugin_integrator_name Prophesee\n";
  s += "% plugin_name hal_plugin_prophesee\n";
  s += "% end\n";
  return s;
}

}  // namespace evlink::io
