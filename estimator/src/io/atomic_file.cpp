#include "atomic_file.hpp"

#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>

#include "evlink/core/error.hpp"

namespace evlink::io {

namespace {
std::string describe(const std::filesystem::path& p, const char* action, int err) {
  return p.string() + ": cannot " + action + ": " + std::strerror(err);
}
}  // namespace

AtomicFile::AtomicFile(std::filesystem::path path) : path_(std::move(path)) {
  partial_ = path_;
  partial_ += ".partial";
  file_ = std::fopen(partial_.c_str(), "wb");
  if (file_ == nullptr) throw IoError(describe(partial_, "create", errno));
}

AtomicFile::~AtomicFile() {
  if (file_ != nullptr) std::fclose(file_);
  if (!committed_) {
    std::error_code ec;  // best effort: a destructor must not throw
    std::filesystem::remove(partial_, ec);
  }
}

void AtomicFile::write(const void* data, std::size_t size) {
  if (file_ == nullptr) throw IoError(partial_.string() + ": write after commit");
  if (size == 0) return;
  if (std::fwrite(data, 1, size, file_) != size) throw IoError(describe(partial_, "write", errno));
  size_ += size;
}

void AtomicFile::commit() {
  if (file_ == nullptr) throw IoError(partial_.string() + ": committed twice");
  std::FILE* f = file_;
  file_ = nullptr;
  // fclose also reports errors of the final buffered write (e.g. a full disk).
  const bool flushed = std::fflush(f) == 0;
  const int flush_errno = errno;
  const bool closed = std::fclose(f) == 0;
  if (!flushed || !closed) throw IoError(describe(partial_, "write", flushed ? errno : flush_errno));
  std::error_code ec;
  std::filesystem::rename(partial_, path_, ec);
  if (ec) throw IoError(partial_.string() + ": cannot rename to " + path_.string() + ": " + ec.message());
  committed_ = true;
}

}  // namespace evlink::io
