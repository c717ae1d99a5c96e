// Pooled events as text: `t_us,p` lines, events summed over a region with no x/y, as in the
// LED-beacon recordings of Wang et al. 2022 (shared/data/wang2022). The decoder consumes them.
//
// Accepted lines: comments starting with '#' (anywhere), blank lines, CRLF line ends, one column
// header `t_us,p` (or `t,p`) before the first event, and events `t,p` with t a non-negative
// integer µs and p one of -1, +1, 1 (ON) or 0 (OFF), spaces or tabs around fields allowed.
// Anything else throws FormatError naming the file and the 1-based line, as does a time lower
// than the previous event's (the decoder integrates in time order) and text after the last
// newline (a file cut mid-line would otherwise end with a short, valid-looking number).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "evlink/core/event.hpp"

namespace evlink::io {

/// One pooled event.
struct PooledEvent {
  TimeUs t = 0;                ///< timestamp (µs)
  std::int8_t polarity = 0;    ///< +1 ON, -1 OFF

  friend constexpr bool operator==(const PooledEvent&, const PooledEvent&) = default;
};

/// Incremental parser: feed the text in chunks of any size (e.g. from a gzip stream), then call
/// finish(). Memory is the current incomplete line only.
class PooledCsvParser {
 public:
  /// `file` names the source in error messages (empty: "<memory>").
  explicit PooledCsvParser(std::string file = {});

  /// Parses the complete lines of `chunk` (plus the line left open by the previous chunk) and
  /// appends their events to `out`.
  void feed(std::string_view chunk, std::vector<PooledEvent>& out);

  /// Ends the input: throws FormatError when text follows the last newline. Call once after
  /// the last feed().
  void finish();

  /// Lines consumed so far.
  [[nodiscard]] std::uint64_t lines() const noexcept { return line_; }

 private:
  void parse_line(std::string_view line, std::vector<PooledEvent>& out);
  [[noreturn]] void fail(const std::string& what) const;

  std::string file_;
  std::string carry_;  // an incomplete line from the previous chunk
  std::uint64_t line_ = 0;
  TimeUs last_t_ = 0;
  bool seen_event_ = false;
  bool seen_header_ = false;
};

/// Parses a whole pooled CSV text. `file` names it in error messages.
[[nodiscard]] std::vector<PooledEvent> parse_pooled_csv(std::string_view text, const std::string& file);

}  // namespace evlink::io
