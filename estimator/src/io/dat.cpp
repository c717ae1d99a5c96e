#include "evlink/io/dat.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string_view>
#include <vector>

#include "buffered_source.hpp"
#include "event_file_writer.hpp"
#include "evlink/core/error.hpp"

namespace evlink::io {

namespace {

constexpr std::size_t kRecordBytes = 8;
constexpr std::uint8_t kTypeEvent2d = 0;
constexpr std::uint8_t kTypeEventCd = 12;
constexpr std::uint8_t kTypeExtTrigger = 14;
constexpr std::uint32_t kCoordMask = 0x3FFF;
constexpr std::uint32_t kHalfWrap = 0x80000000u;
// Header lines are short; this bounds the memory a file without newlines can make us use.
constexpr std::size_t kMaxHeaderLine = 64 * 1024;
constexpr std::size_t kWriteFlushBytes = 1 << 20;

std::uint32_t le32(const std::uint8_t* p) noexcept {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

void put_le32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}

bool iequals(std::string_view a, std::string_view b) noexcept {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char c, char d) {
           auto lower = [](char ch) { return (ch >= 'A' && ch <= 'Z') ? static_cast<char>(ch - 'A' + 'a') : ch; };
           return lower(c) == lower(d);
         });
}

// Every DAT error names its byte offset, a read error too.
using ByteSource = detail::BufferedSource<std::span<const std::uint8_t>, true>;

class DatReader final : public EventReader {
 public:
  /// `source_args` construct the byte source (a path and a buffer size, or a memory span).
  template <typename... SourceArgs>
  explicit DatReader(std::string name, SourceArgs&&... source_args)
      : src_(std::forward<SourceArgs>(source_args)...), name_(std::move(name)) {
    info_.format = Format::kDat;
    parse_header();
  }

  [[nodiscard]] const StreamInfo& info() const noexcept override { return info_; }
  [[nodiscard]] const DecodeStats& stats() const noexcept override { return stats_; }

  std::size_t read(std::span<Event> out, std::vector<TriggerEvent>* triggers) override {
    if (triggers_only_) {
      read_triggers(triggers);
      return 0;
    }
    std::size_t n = 0;
    while (n < out.size()) {
      const auto v = src_.view();
      std::size_t records = v.size() / kRecordBytes;
      if (records == 0) {
        if (src_.fill(name_)) continue;
        if (!v.empty()) {
          stats_.trailing_bytes += v.size();
          src_.consume(v.size());
        }
        break;
      }
      records = std::min(records, out.size() - n);
      const bool check_bounds = info_.geometry.known();
      const std::uint8_t* p = v.data();
      for (std::size_t r = 0; r < records; ++r, p += kRecordBytes) {
        const std::uint32_t w = le32(p + 4);
        const std::uint32_t pol = w >> 28;
        if (pol > 1) bad_polarity(pol, r);
        const TimeUs t = unroll(le32(p));
        const auto x = static_cast<std::uint16_t>(w & kCoordMask);
        const auto y = static_cast<std::uint16_t>((w >> 14) & kCoordMask);
        if (check_bounds && !info_.geometry.contains(x, y)) {
          ++stats_.out_of_bounds;
          continue;
        }
        out[n++] = Event{x, y, static_cast<std::int16_t>(pol), 0, t};
      }
      stats_.words += records;
      src_.consume(records * kRecordBytes);
    }
    return n;
  }

 private:
  [[noreturn]] void fail(std::uint64_t offset, const std::string& what) const {
    throw FormatError(name_, offset, "DAT: " + what);
  }
  [[noreturn]] void bad_polarity(std::uint32_t pol, std::size_t record) const {
    fail(src_.offset() + record * kRecordBytes,
         "polarity nibble " + std::to_string(pol) + " is not 0 or 1 (not a DAT event record)");
  }

  // 32-bit record time -> 64-bit µs (see the header comment for the wrap rule).
  TimeUs unroll(std::uint32_t ts) noexcept {
    if (ts < prev_ts_) {
      if (prev_ts_ - ts > kHalfWrap) {
        ++loops_;
        ++stats_.time_wraps;
      } else {
        ++stats_.time_backwards;
      }
    }
    prev_ts_ = ts;
    return static_cast<TimeUs>((loops_ << 32) | ts);
  }

  void read_triggers(std::vector<TriggerEvent>* triggers) {
    for (;;) {
      const auto v = src_.view();
      const std::size_t records = v.size() / kRecordBytes;
      if (records == 0) {
        if (src_.fill(name_)) continue;
        if (!v.empty()) {
          stats_.trailing_bytes += v.size();
          src_.consume(v.size());
        }
        return;
      }
      const std::uint8_t* p = v.data();
      for (std::size_t r = 0; r < records; ++r, p += kRecordBytes) {
        const std::uint32_t w = le32(p + 4);
        const std::uint32_t pol = w & 0xF;
        if (pol > 1) bad_polarity(pol, r);
        const TimeUs t = unroll(le32(p));
        if (triggers != nullptr) {
          triggers->push_back(
              TriggerEvent{t, static_cast<std::int16_t>(pol), static_cast<std::int16_t>((w >> 26) & 0x3F)});
        }
      }
      stats_.words += records;
      src_.consume(records * kRecordBytes);
    }
  }

  void parse_header() {
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    for (;;) {
      auto v = src_.view();
      if (v.size() < 2) {
        if (src_.fill(name_, kMaxHeaderLine)) continue;
        break;
      }
      if (v[0] != '%' || v[1] != ' ') break;
      const auto* nl = static_cast<const std::uint8_t*>(std::memchr(v.data(), '\n', v.size()));
      if (nl == nullptr) {
        if (src_.fill(name_, kMaxHeaderLine)) continue;
        if (src_.full()) fail(src_.offset(), "header line longer than " + std::to_string(kMaxHeaderLine) + " bytes");
        fail(src_.offset(), "file ends inside a header line");
      }
      const auto len = static_cast<std::size_t>(nl - v.data());
      std::string_view line(reinterpret_cast<const char*>(v.data()) + 2, len - 2);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      const std::uint64_t line_offset = src_.offset();
      const bool end = header_line(line, line_offset, width, height);
      src_.consume(len + 1);
      if (end) break;
    }
    if (width != 0 && height != 0) {
      info_.geometry = Geometry{static_cast<std::uint16_t>(width), static_cast<std::uint16_t>(height)};
    }

    while (src_.view().size() < 2 && src_.fill(name_)) {
    }
    const auto v = src_.view();
    if (v.size() < 2) fail(src_.offset(), "no event type and size bytes after the header");
    const std::uint8_t type = v[0];
    const std::uint8_t size = v[1];
    if (type == kTypeExtTrigger) {
      triggers_only_ = true;
    } else if (type != kTypeEvent2d && type != kTypeEventCd) {
      fail(src_.offset(), "unsupported event type " + std::to_string(type) +
                               " (expected 0 or 12 for CD events, 14 for triggers)");
    }
    if (size != kRecordBytes) {
      fail(src_.offset() + 1, "event size " + std::to_string(size) + " bytes, expected 8");
    }
    info_.header["event_type"] = std::to_string(type);
    src_.consume(2);
    info_.data_offset = src_.offset();
  }

  // Stores one `% key value` line; returns true at `% end`.
  bool header_line(std::string_view line, std::uint64_t offset, std::uint32_t& width, std::uint32_t& height) {
    auto is_space = [](char c) { return c == ' ' || c == '\t'; };
    std::vector<std::string_view> tokens;
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && is_space(line[i])) ++i;
      const std::size_t start = i;
      while (i < line.size() && !is_space(line[i])) ++i;
      if (i > start) tokens.push_back(line.substr(start, i - start));
    }
    if (tokens.empty()) return false;
    const std::string_view key = tokens[0];
    if (key == "end") return true;
    std::string value;
    for (std::size_t k = 1; k < tokens.size(); ++k) {
      if (k > 1) value += ' ';
      value += tokens[k];
    }
    if (iequals(key, "width") || iequals(key, "height")) {
      const std::uint32_t n = parse_dimension(value, offset, key);
      (iequals(key, "width") ? width : height) = n;
    }
    info_.header[std::string(key)] = std::move(value);
    return false;
  }

  std::uint32_t parse_dimension(const std::string& value, std::uint64_t offset, std::string_view key) const {
    std::uint32_t n = 0;
    bool ok = !value.empty() && value.size() <= 5;
    for (const char c : value) {
      if (c < '0' || c > '9') ok = false;
      if (ok) n = n * 10 + static_cast<std::uint32_t>(c - '0');
    }
    if (!ok || n == 0 || n > 65535) {
      fail(offset, "header " + std::string(key) + " '" + value + "' is not a size in 1..65535 px");
    }
    return n;
  }

  ByteSource src_;
  std::string name_;
  StreamInfo info_;
  DecodeStats stats_;
  bool triggers_only_ = false;
  std::uint32_t prev_ts_ = 0;
  std::uint64_t loops_ = 0;
};

std::string utc_date_time() {
  using namespace std::chrono;
  const auto now = floor<seconds>(system_clock::now());
  const auto day = floor<days>(now);
  const year_month_day ymd{day};
  const hh_mm_ss hms{now - day};
  std::array<char, 40> buf{};
  std::snprintf(buf.data(), buf.size(), "%04d-%02u-%02u %02d:%02d:%02d", static_cast<int>(ymd.year()),
                static_cast<unsigned>(ymd.month()), static_cast<unsigned>(ymd.day()),
                static_cast<int>(hms.hours().count()), static_cast<int>(hms.minutes().count()),
                static_cast<int>(hms.seconds().count()));
  return buf.data();
}

class DatWriter final : public detail::EventFileWriter {
 public:
  DatWriter(const std::filesystem::path& path, Geometry geometry) : EventFileWriter(path, "DAT"), geometry_(geometry) {
    std::string header;
    if (geometry_.known()) header += "% Height " + std::to_string(geometry_.height) + "\n";
    header += "% Version 2\n";
    if (geometry_.known()) header += "% Width " + std::to_string(geometry_.width) + "\n";
    header += "% date " + utc_date_time() + "\n% end\n";
    buf_.assign(header.begin(), header.end());
    buf_.push_back(kTypeEventCd);
    buf_.push_back(static_cast<std::uint8_t>(kRecordBytes));
    offset_ = buf_.size();
  }

  void write(EventSpan events) override {
    check_open();
    for (const Event& e : events) {
      check(e);
      const std::size_t at = buf_.size();
      buf_.resize(at + kRecordBytes);
      const std::uint32_t w = static_cast<std::uint32_t>(e.x) | (static_cast<std::uint32_t>(e.y) << 14) |
                              (static_cast<std::uint32_t>(e.p) << 28);
      put_le32(buf_.data() + at, static_cast<std::uint32_t>(static_cast<std::uint64_t>(e.t) & 0xFFFFFFFFu));
      put_le32(buf_.data() + at + 4, w);
      offset_ += kRecordBytes;
      last_t_ = e.t;
      if (buf_.size() >= kWriteFlushBytes) flush();
    }
  }

  // write_triggers(), close(): detail::EventFileWriter.

 private:
  void check(const Event& e) const {
    auto fail = [&](const std::string& what) { throw FormatError(name_, offset_, "DAT: " + what); };
    check_time(e, fail);
    if (e.x > kCoordMask || e.y > kCoordMask || (geometry_.known() && !geometry_.contains(e.x, e.y))) {
      fail("event (" + std::to_string(e.x) + "," + std::to_string(e.y) + ") outside the geometry " +
           std::to_string(geometry_.width) + "x" + std::to_string(geometry_.height) + " (or above 14 bits)");
    }
    check_polarity(e, fail);
    const auto t = static_cast<std::uint64_t>(e.t);
    const auto prev = static_cast<std::uint64_t>(last_t_);
    if ((t >> 32) != (prev >> 32) && t - prev >= kHalfWrap) {
      fail("time " + std::to_string(e.t) + " us cannot be stored in the 32-bit DAT time field (" +
           (last_t_ == 0 ? std::string("first event at or beyond 2^32 us")
                         : "a step of " + std::to_string(t - prev) + " us across a 2^32 us wrap") +
           ")");
    }
  }

  void flush() override {
    if (!buf_.empty()) file_.write(buf_.data(), buf_.size());
    buf_.clear();
  }

  Geometry geometry_;
  std::vector<std::uint8_t> buf_;
  std::uint64_t offset_ = 0;  // file offset of the next record (for error messages)
};

}  // namespace

std::unique_ptr<EventReader> open_dat_reader(const std::filesystem::path& path, const ReadOptions& options) {
  return std::make_unique<DatReader>(path.string(), path, options.buffer_bytes);
}

std::unique_ptr<EventReader> open_dat_memory_reader(std::span<const std::uint8_t> data, std::string name,
                                                    const ReadOptions& /*options*/) {
  return std::make_unique<DatReader>(std::move(name), data);
}

std::unique_ptr<EventWriter> open_dat_writer(const std::filesystem::path& path, Geometry geometry) {
  return std::make_unique<DatWriter>(path, geometry);
}

}  // namespace evlink::io
