// Typed errors. Every error that bad input or a bad configuration can cause is one of these;
// the CLI turns any of them into a one-line message and exit code 1.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace evlink {

/// Base of all evlink errors.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What a FormatError's offset counts.
enum class OffsetKind : std::uint8_t {
  kByte,     ///< byte offset in a binary file ("file: byte N")
  kLine,     ///< 1-based line of a text file ("file:line N")
  kEvent,    ///< 0-based index of the event handed to a writer ("file: event N")
  kTrigger,  ///< 0-based index of the trigger handed to a writer ("file: trigger N")
};

/// Malformed or unsupported input data. Names the file (may be empty for in-memory data) and
/// where the problem is: a byte offset or a line number when reading, the index of the offending
/// event (or trigger) when writing.
class FormatError : public Error {
 public:
  FormatError(std::string file, std::uint64_t offset, const std::string& what, OffsetKind kind = OffsetKind::kByte)
      : Error(compose(file, offset, what, kind)), file_(std::move(file)), offset_(offset), kind_(kind) {}
  /// Compatibility: offset_is_line selects kLine over kByte.
  FormatError(std::string file, std::uint64_t offset, const std::string& what, bool offset_is_line)
      : FormatError(std::move(file), offset, what, offset_is_line ? OffsetKind::kLine : OffsetKind::kByte) {}

  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] std::uint64_t offset() const noexcept { return offset_; }
  [[nodiscard]] OffsetKind offset_kind() const noexcept { return kind_; }

 private:
  static std::string compose(const std::string& file, std::uint64_t offset, const std::string& what, OffsetKind kind) {
    std::string s = file.empty() ? std::string("<memory>") : file;
    switch (kind) {
      case OffsetKind::kByte: s += ": byte "; break;
      case OffsetKind::kLine: s += ":line "; break;
      case OffsetKind::kEvent: s += ": event "; break;
      case OffsetKind::kTrigger: s += ": trigger "; break;
    }
    s += std::to_string(offset);
    s += ": ";
    s += what;
    return s;
  }
  std::string file_;
  std::uint64_t offset_;
  OffsetKind kind_;
};

class IoError : public Error {
 public:
  using Error::Error;
};

/// An invalid configuration value. The message names the field and its unit.
class ConfigError : public Error {
 public:
  ConfigError(std::string field, const std::string& what)
      : Error(field + ": " + what), field_(std::move(field)) {}
  [[nodiscard]] const std::string& field() const noexcept { return field_; }

 private:
  std::string field_;
};

/// Throws ConfigError(field, message) unless cond holds. For use in Config validation.
inline void require(bool cond, const char* field, const std::string& message) {
  if (!cond) throw ConfigError(field, message);
}

}  // namespace evlink
