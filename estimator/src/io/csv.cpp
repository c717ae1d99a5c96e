#include "evlink/io/csv.hpp"

#include <algorithm>
#include <charconv>
#include <cstring>
#include <vector>

#include "buffered_source.hpp"
#include "event_file_writer.hpp"
#include "evlink/core/error.hpp"

namespace evlink::io {

namespace {

constexpr std::size_t kMaxLine = 64 * 1024;
constexpr std::size_t kWriteBufferBytes = 1 << 20;
constexpr std::size_t kMaxLineChars = 64;  // "65535,65535,1,-9223372036854775808\n" fits easily
constexpr std::uint32_t kMaxCoord = 65535;

bool is_blank(char c) noexcept { return c == ' ' || c == '\t'; }

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && (is_blank(s.front()) || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (is_blank(s.back()) || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

// Lines may straddle a refill; errors are reported by line, so a read error names no offset.
using TextSource = detail::BufferedSource<std::string_view, false>;

class CsvReader final : public EventReader {
 public:
  /// `source_args` construct the text source (a path and a buffer size, or a string_view).
  template <typename... SourceArgs>
  explicit CsvReader(std::string name, SourceArgs&&... source_args)
      : src_(std::forward<SourceArgs>(source_args)...), name_(std::move(name)) {
    info_.format = Format::kCsv;
    parse_header();
  }

  [[nodiscard]] const StreamInfo& info() const noexcept override { return info_; }
  [[nodiscard]] const DecodeStats& stats() const noexcept override { return stats_; }

  std::size_t read(std::span<Event> out, std::vector<TriggerEvent>* /*triggers*/) override {
    std::size_t n = 0;
    std::string_view line;
    std::size_t advance = 0;
    while (n < out.size() && peek_line(line, advance)) {
      const std::uint64_t lineno = line_ + 1;
      if (parse_event(line, lineno, out[n])) ++n;
      line_ = lineno;
      src_.consume(advance);
    }
    stats_.words = line_;
    return n;
  }

 private:
  [[noreturn]] void fail(std::uint64_t line, const std::string& what) const {
    throw FormatError(name_, line, "CSV: " + what, true);
  }

  // The next line (without its '\n') and the bytes to consume for it; false at the end.
  bool peek_line(std::string_view& line, std::size_t& advance) {
    for (;;) {
      const std::string_view v = src_.view();
      if (const void* nl = std::memchr(v.data(), '\n', v.size()); nl != nullptr) {
        const auto len = static_cast<std::size_t>(static_cast<const char*>(nl) - v.data());
        line = v.substr(0, len);
        advance = len + 1;
        return true;
      }
      if (src_.fill(name_, kMaxLine)) continue;
      if (src_.full()) fail(line_ + 1, "line longer than " + std::to_string(kMaxLine) + " bytes");
      // Every writer ends its last line; text after the last newline is a file cut mid-line,
      // whose last number would otherwise be read short.
      if (!trim(v).empty()) fail(line_ + 1, "last line has no newline (file truncated?)");
      src_.consume(v.size());
      return false;
    }
  }

  // One integer field and its separator. `index` is 0..3 (x, y, p, t).
  template <typename T>
  void field(const char*& p, const char* end, T& value, int index, std::uint64_t lineno) const {
    static constexpr const char* kNames[4] = {"x", "y", "p", "t"};
    while (p != end && is_blank(*p)) ++p;
    const char* start = p;
    const auto [ptr, ec] = std::from_chars(p, end, value);
    if (ec != std::errc{}) {
      const char* stop = start;
      while (stop != end && *stop != ',' && stop - start < 24) ++stop;
      const std::string text(start, stop);
      if (index == 0 && !text.empty() && text.front() == '%') fail(lineno, "'%' header line after the first event");
      if (ec == std::errc::result_out_of_range) {
        fail(lineno, std::string("field ") + kNames[index] + " '" + text + "' is out of range");
      }
      if (text.empty()) fail(lineno, std::string("field ") + kNames[index] + " is empty");
      fail(lineno, std::string("field ") + kNames[index] + " '" + text + "' is not a " +
                       (index == 3 ? "decimal integer" : "non-negative decimal integer"));
    }
    p = ptr;
    while (p != end && is_blank(*p)) ++p;
    if (index < 3) {
      if (p == end) {
        fail(lineno, "wrong field count: " + std::to_string(index + 1) + " fields, expected 4 (x,y,p,t)");
      }
      if (*p != ',') {
        fail(lineno, std::string("field ") + kNames[index] + " is not a decimal integer (unexpected '" +
                         std::string(1, *p) + "')");
      }
      ++p;
    } else if (p != end) {
      if (*p == ',') fail(lineno, "wrong field count: more than 4 fields, expected 4 (x,y,p,t)");
      fail(lineno, std::string("field t is not a decimal integer (unexpected '") + std::string(1, *p) + "')");
    }
  }

  // Parses one data line into e; returns false for a blank line.
  bool parse_event(std::string_view line, std::uint64_t lineno, Event& e) {
    const char* p = line.data();
    const char* end = p + line.size();
    if (p != end && end[-1] == '\r') --end;
    std::uint32_t x = 0;
    std::uint32_t y = 0;
    std::uint32_t pol = 0;
    TimeUs t = 0;
    // Fast path for the common blank-free line; blank lines are rare.
    if (p == end || is_blank(*p)) {
      const char* q = p;
      while (q != end && is_blank(*q)) ++q;
      if (q == end) return false;
    }
    field(p, end, x, 0, lineno);
    field(p, end, y, 1, lineno);
    field(p, end, pol, 2, lineno);
    field(p, end, t, 3, lineno);
    if (x > kMaxCoord || y > kMaxCoord) {
      fail(lineno, "coordinate (" + std::to_string(x) + "," + std::to_string(y) + ") above 65535");
    }
    if (check_bounds_ && !info_.geometry.contains(x, y)) {
      fail(lineno, "event (" + std::to_string(x) + "," + std::to_string(y) + ") outside the geometry " +
                       std::to_string(info_.geometry.width) + "x" + std::to_string(info_.geometry.height));
    }
    if (pol > 1) fail(lineno, "p=" + std::to_string(pol) + ": polarity must be 0 or 1");
    if (t < 0) fail(lineno, "negative time " + std::to_string(t) + " us");
    if (t < last_t_) {
      fail(lineno, "time goes backwards: " + std::to_string(t) + " us after " + std::to_string(last_t_) + " us");
    }
    last_t_ = t;
    e = Event{static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y), static_cast<std::int16_t>(pol), 0, t};
    return true;
  }

  void parse_header() {
    std::string_view line;
    std::size_t advance = 0;
    bool column_header_seen = false;
    while (peek_line(line, advance)) {
      const std::uint64_t lineno = line_ + 1;
      const std::string_view s = trim(line);
      if (!s.empty() && s.front() == '%') {
        header_line(s.substr(1), lineno);
      } else if (!s.empty()) {
        if (column_header_seen || s != "x,y,p,t") break;
        column_header_seen = true;
      }
      line_ = lineno;
      src_.consume(advance);
    }
    check_bounds_ = info_.geometry.known();
  }

  void header_line(std::string_view s, std::uint64_t lineno) {
    const std::size_t colon = s.find(':');
    const std::string_view key = trim(s.substr(0, colon));
    const std::string_view value = colon == std::string_view::npos ? std::string_view{} : trim(s.substr(colon + 1));
    if (key == "geometry") {
      const std::size_t comma = value.find(',');
      const std::uint32_t w = dimension(value.substr(0, comma), lineno);
      const std::uint32_t h =
          comma == std::string_view::npos ? 0 : dimension(value.substr(comma + 1), lineno);
      if (h == 0) fail(lineno, "'%geometry:" + std::string(value) + "' is not '%geometry:W,H'");
      info_.geometry = Geometry{static_cast<std::uint16_t>(w), static_cast<std::uint16_t>(h)};
    }
    info_.header[std::string(key)] = std::string(value);
  }

  std::uint32_t dimension(std::string_view s, std::uint64_t lineno) const {
    s = trim(s);
    std::uint32_t v = 0;
    const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc{} || ptr != s.data() + s.size() || v == 0 || v > kMaxCoord) {
      fail(lineno, "geometry size '" + std::string(s) + "' is not in 1..65535 px");
    }
    return v;
  }

  TextSource src_;
  std::string name_;
  StreamInfo info_;
  DecodeStats stats_;
  std::uint64_t line_ = 0;  // lines consumed so far
  TimeUs last_t_ = 0;
  bool check_bounds_ = false;
};

class CsvWriter final : public detail::EventFileWriter {
 public:
  CsvWriter(const std::filesystem::path& path, Geometry geometry)
      : EventFileWriter(path, "CSV"), geometry_(geometry), buf_(kWriteBufferBytes) {
    if (geometry_.known()) {
      const std::string header =
          "%geometry:" + std::to_string(geometry_.width) + "," + std::to_string(geometry_.height) + "\n";
      std::memcpy(buf_.data(), header.data(), header.size());
      used_ = header.size();
      line_ = 1;
    }
  }

  void write(EventSpan events) override {
    check_open();
    for (const Event& e : events) {
      check(e);
      if (buf_.size() - used_ < kMaxLineChars) flush();
      char* p = buf_.data() + used_;
      char* const end = buf_.data() + buf_.size();
      p = std::to_chars(p, end, e.x).ptr;
      *p++ = ',';
      p = std::to_chars(p, end, e.y).ptr;
      *p++ = ',';
      *p++ = e.p != 0 ? '1' : '0';
      *p++ = ',';
      p = std::to_chars(p, end, e.t).ptr;
      *p++ = '\n';
      used_ = static_cast<std::size_t>(p - buf_.data());
      ++line_;
      last_t_ = e.t;
    }
  }

  // write_triggers(), close(): detail::EventFileWriter.

 private:
  void check(const Event& e) const {
    auto fail = [&](const std::string& what) { throw FormatError(name_, line_ + 1, "CSV: " + what, true); };
    check_time(e, fail);
    if (geometry_.known() && !geometry_.contains(e.x, e.y)) {
      fail("event (" + std::to_string(e.x) + "," + std::to_string(e.y) + ") outside the geometry " +
           std::to_string(geometry_.width) + "x" + std::to_string(geometry_.height));
    }
    check_polarity(e, fail);
  }

  void flush() override {
    if (used_ != 0) file_.write(buf_.data(), used_);
    used_ = 0;
  }

  Geometry geometry_;
  std::vector<char> buf_;
  std::size_t used_ = 0;
  std::uint64_t line_ = 0;  // lines written so far
};

}  // namespace

std::unique_ptr<EventReader> open_csv_reader(const std::filesystem::path& path, const ReadOptions& options) {
  return std::make_unique<CsvReader>(path.string(), path, options.buffer_bytes);
}

std::unique_ptr<EventReader> open_csv_memory_reader(std::string_view text, std::string name,
                                                    const ReadOptions& /*options*/) {
  return std::make_unique<CsvReader>(std::move(name), text);
}

std::unique_ptr<EventWriter> open_csv_writer(const std::filesystem::path& path, Geometry geometry) {
  return std::make_unique<CsvWriter>(path, geometry);
}

}  // namespace evlink::io
