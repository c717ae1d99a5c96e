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

/// Malformed or unsupported input data. Names the file (may be empty for in-memory data)
/// and the byte offset (or line number for text formats) where the problem was found.
class FormatError : public Error {
 public:
  FormatError(std::string file, std::uint64_t offset, const std::string& what, bool offset_is_line = false)
      : Error(compose(file, offset, what, offset_is_line)), file_(std::move(file)), offset_(offset) {}

  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] std::uint64_t offset() const noexcept { return offset_; }

 private:
  static std::string compose(const std::string& file, std::uint64_t offset, const std::string& what,
                             bool offset_is_line) {
    std::string s = file.empty() ? std::string("<memory>") : file;
    s += offset_is_line ? ":line " : ": byte ";
    s += std::to_string(offset);
    s += ": ";
    s += what;
    return s;
  }
  std::string file_;
  std::uint64_t offset_;
};

/// An I/O failure (cannot open, read or write a file).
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
