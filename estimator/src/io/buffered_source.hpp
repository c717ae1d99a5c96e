// The input of the line- and record-based readers (CSV, DAT): the unread bytes of a file, in one
// refillable buffer, or of a memory block (the block itself). Internal.
//
// Both readers parse units (lines, header lines, 8-byte records) that may straddle the end of a
// buffer; fill() keeps the unread tail in front of the next read, so that the parsers only ever
// see whole units or learn that the input has ended.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <type_traits>
#include <vector>

#include "evlink/core/error.hpp"

namespace evlink::io::detail {

/// `View` is what view() returns (std::string_view for text, std::span<const std::uint8_t> for
/// bytes). `kReadErrorOffset`: whether a read error names the byte offset (the DAT reader
/// reports every error by byte offset, the CSV reader by line).
template <class View, bool kReadErrorOffset>
class BufferedSource {
 public:
  using Byte = std::remove_const_t<typename View::value_type>;

  /// Smallest file buffer (a smaller request would refill for every few bytes).
  static constexpr std::size_t kMinBuffer = 64;

  explicit BufferedSource(View data) : cur_(data.data()), end_(data.data() + data.size()) {}

  /// Throws IoError when `path` cannot be opened.
  BufferedSource(const std::filesystem::path& path, std::size_t buffer_bytes)
      : in_(path, std::ios::binary), buf_(std::max(buffer_bytes, kMinBuffer)), from_file_(true) {
    if (!in_) throw IoError(path.string() + ": cannot open for reading");
    cur_ = end_ = buf_.data();
  }

  [[nodiscard]] View view() const noexcept { return {cur_, static_cast<std::size_t>(end_ - cur_)}; }
  /// Bytes consumed since the start of the input.
  [[nodiscard]] std::uint64_t offset() const noexcept { return offset_; }
  void consume(std::size_t n) noexcept {
    cur_ += n;
    offset_ += n;
  }

  /// Keeps the unread bytes and appends more from the file. When the buffer is already full of
  /// unread bytes it grows, up to max_bytes. Returns false when nothing could be added.
  bool fill(const std::string& name, std::size_t max_bytes = 0) {
    if (!from_file_ || eof_) return false;
    const auto keep = static_cast<std::size_t>(end_ - cur_);
    if (keep == buf_.size()) {
      if (buf_.size() >= max_bytes) return false;
      std::vector<Byte> bigger(std::min(max_bytes, 2 * buf_.size()));
      std::memcpy(bigger.data(), cur_, keep);
      buf_.swap(bigger);
    } else if (keep != 0) {
      std::memmove(buf_.data(), cur_, keep);
    }
    cur_ = buf_.data();
    end_ = cur_ + keep;
    in_.read(reinterpret_cast<char*>(buf_.data() + keep), static_cast<std::streamsize>(buf_.size() - keep));
    const auto got = static_cast<std::size_t>(in_.gcount());
    if (in_.bad()) {
      if constexpr (kReadErrorOffset) {
        throw IoError(name + ": read error at byte " + std::to_string(offset_ + keep));
      } else {
        throw IoError(name + ": read error");
      }
    }
    if (got < buf_.size() - keep) eof_ = true;
    end_ += got;
    return got != 0;
  }

  /// True when a file's buffer holds only unread bytes (fill() could not add any without growing).
  [[nodiscard]] bool full() const noexcept {
    return from_file_ && static_cast<std::size_t>(end_ - cur_) == buf_.size();
  }

 private:
  std::ifstream in_;
  std::vector<Byte> buf_;
  const Byte* cur_ = nullptr;
  const Byte* end_ = nullptr;
  std::uint64_t offset_ = 0;
  bool from_file_ = false;
  bool eof_ = false;
};

}  // namespace evlink::io::detail
