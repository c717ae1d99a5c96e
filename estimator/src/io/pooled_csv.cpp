#include "evlink/io/pooled_csv.hpp"

#include <charconv>
#include <cstring>

#include "evlink/core/error.hpp"

namespace evlink::io {

namespace {

// Lines are tiny; a longer "line" is not this format, and the cap bounds the carried memory.
constexpr std::size_t kMaxLine = 64 * 1024;

bool is_blank(char c) noexcept { return c == ' ' || c == '\t' || c == '\r'; }

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

}  // namespace

PooledCsvParser::PooledCsvParser(std::string file) : file_(std::move(file)) {}

void PooledCsvParser::fail(const std::string& what) const {
  throw FormatError(file_, line_ + 1, "pooled CSV: " + what, true);
}

void PooledCsvParser::feed(std::string_view chunk, std::vector<PooledEvent>& out) {
  while (!chunk.empty()) {
    const void* nl = std::memchr(chunk.data(), '\n', chunk.size());
    if (nl == nullptr) {
      if (carry_.size() + chunk.size() > kMaxLine) fail("line longer than " + std::to_string(kMaxLine) + " bytes");
      carry_.append(chunk);
      return;
    }
    const auto len = static_cast<std::size_t>(static_cast<const char*>(nl) - chunk.data());
    if (carry_.empty()) {
      parse_line(chunk.substr(0, len), out);
    } else {
      if (carry_.size() + len > kMaxLine) fail("line longer than " + std::to_string(kMaxLine) + " bytes");
      carry_.append(chunk.substr(0, len));
      parse_line(carry_, out);
      carry_.clear();
    }
    ++line_;
    chunk.remove_prefix(len + 1);
  }
}

void PooledCsvParser::finish() {
  // Text after the last newline is a file cut mid-line (its last number would read short).
  if (!trim(carry_).empty()) fail("last line has no newline (file truncated?)");
  carry_.clear();
}

void PooledCsvParser::parse_line(std::string_view line, std::vector<PooledEvent>& out) {
  const std::string_view s = trim(line);
  if (s.empty() || s.front() == '#') return;
  const std::size_t comma = s.find(',');
  if (comma == std::string_view::npos) fail("expected 't_us,p', got '" + std::string(s.substr(0, 40)) + "'");
  const std::string_view ts = trim(s.substr(0, comma));
  const std::string_view ps = trim(s.substr(comma + 1));
  if (!seen_event_ && !seen_header_ && (ts == "t_us" || ts == "t") && ps == "p") {
    seen_header_ = true;
    return;
  }
  if (ps.find(',') != std::string_view::npos) fail("wrong field count: expected 2 (t_us,p)");
  TimeUs t = 0;
  const auto [tp, tec] = std::from_chars(ts.data(), ts.data() + ts.size(), t);
  if (tec != std::errc{} || tp != ts.data() + ts.size()) {
    fail("time '" + std::string(ts.substr(0, 40)) + "' is not a decimal integer (us)");
  }
  if (t < 0) fail("negative time " + std::to_string(t) + " us");
  if (seen_event_ && t < last_t_) {
    fail("time goes backwards: " + std::to_string(t) + " us after " + std::to_string(last_t_) + " us");
  }
  std::int8_t polarity = 0;
  if (ps == "1" || ps == "+1") {
    polarity = 1;
  } else if (ps == "-1" || ps == "0") {
    polarity = -1;
  } else {
    fail("polarity '" + std::string(ps.substr(0, 40)) + "' is not -1, +1, 0 or 1");
  }
  out.push_back(PooledEvent{t, polarity});
  last_t_ = t;
  seen_event_ = true;
}

std::vector<PooledEvent> parse_pooled_csv(std::string_view text, const std::string& file) {
  std::vector<PooledEvent> out;
  // About 10 bytes per line in practice; reserving avoids most regrowth of a large file.
  out.reserve(text.size() / 10);
  PooledCsvParser parser(file);
  parser.feed(text, out);
  parser.finish();
  return out;
}

}  // namespace evlink::io
