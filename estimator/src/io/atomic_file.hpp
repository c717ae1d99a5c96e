// Output file that appears under its final name only when complete.
//
// Bytes go to "<path>.partial"; commit() flushes, closes and renames it to <path> (replacing an
// existing file). If the object is destroyed without commit() (an exception unwound the writer),
// the partial file is removed, so a failed conversion never leaves a truncated file behind.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>

namespace evlink::io {

class AtomicFile {
 public:
  /// Creates (truncates) <path>.partial. Throws IoError when it cannot be opened.
  explicit AtomicFile(std::filesystem::path path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  /// Appends bytes. Throws IoError on a write error or after commit().
  void write(const void* data, std::size_t size);
  /// Flushes, closes and renames the partial file to the final path. Throws IoError on
  /// failure (the partial file is then removed) or when called twice.
  void commit();

  [[nodiscard]] const std::filesystem::path& path() const noexcept { return path_; }
  [[nodiscard]] const std::filesystem::path& partial_path() const noexcept { return partial_; }
  /// Bytes written so far.
  [[nodiscard]] std::uint64_t size() const noexcept { return size_; }

 private:
  std::filesystem::path path_;
  std::filesystem::path partial_;
  std::FILE* file_ = nullptr;
  std::uint64_t size_ = 0;
  bool committed_ = false;
};

}  // namespace evlink::io
