#include "evlink/fileio/gzip.hpp"

#include <zlib.h>

#include <array>
#include <fstream>
#include <vector>

#include "evlink/core/error.hpp"

namespace evlink::fileio {

namespace {

constexpr std::size_t kInputChunk = 1 << 16;
constexpr std::size_t kOutputStep = 1 << 18;

// Owns a zlib inflate stream.
class Inflater {
 public:
  explicit Inflater(const std::string& name) {
    // 15 + 16: gzip wrapper only, largest window.
    if (inflateInit2(&zs_, 15 + 16) != Z_OK) throw Error(name + ": zlib initialisation failed");
  }
  ~Inflater() { inflateEnd(&zs_); }
  Inflater(const Inflater&) = delete;
  Inflater& operator=(const Inflater&) = delete;
  z_stream& stream() noexcept { return zs_; }

 private:
  z_stream zs_{};
};

}  // namespace

std::string read_maybe_gzip(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(name + ": cannot open for reading");

  std::vector<char> chunk(kInputChunk);
  auto read_chunk = [&]() -> std::size_t {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    if (in.bad()) throw IoError(name + ": read error");
    return static_cast<std::size_t>(in.gcount());
  };

  std::size_t have = read_chunk();
  const bool gzip = have >= 2 && static_cast<unsigned char>(chunk[0]) == 0x1F &&
                    static_cast<unsigned char>(chunk[1]) == 0x8B;
  std::string out;
  if (!gzip) {
    out.assign(chunk.data(), have);
    while ((have = read_chunk()) != 0) out.append(chunk.data(), have);
    return out;
  }

  Inflater inflater(name);
  z_stream& zs = inflater.stream();
  std::uint64_t consumed = 0;  // compressed bytes handed to zlib before the current chunk
  zs.next_in = reinterpret_cast<Bytef*>(chunk.data());
  zs.avail_in = static_cast<uInt>(have);
  bool member_done = false;
  for (;;) {
    if (zs.avail_in == 0) {
      consumed += have;
      have = read_chunk();
      if (have == 0) break;
      zs.next_in = reinterpret_cast<Bytef*>(chunk.data());
      zs.avail_in = static_cast<uInt>(have);
    }
    if (member_done) {
      // Another member follows (concatenated gzip files), or trailing bytes that are not gzip.
      if (inflateReset(&zs) != Z_OK) throw Error(name + ": zlib reset failed");
      member_done = false;
    }
    const std::size_t old = out.size();
    out.resize(old + kOutputStep);
    zs.next_out = reinterpret_cast<Bytef*>(out.data() + old);
    zs.avail_out = static_cast<uInt>(kOutputStep);
    const int rc = inflate(&zs, Z_NO_FLUSH);
    out.resize(old + (kOutputStep - zs.avail_out));
    const std::uint64_t at = consumed + (have - zs.avail_in);
    if (rc == Z_STREAM_END) {
      member_done = true;
    } else if (rc == Z_DATA_ERROR || rc == Z_NEED_DICT) {
      throw FormatError(name, at, std::string("gzip: corrupt data (") + (zs.msg != nullptr ? zs.msg : "bad stream") + ")");
    } else if (rc == Z_MEM_ERROR) {
      throw Error(name + ": zlib out of memory");
    } else if (rc == Z_BUF_ERROR && zs.avail_in != 0 && zs.avail_out != 0) {
      throw FormatError(name, at, "gzip: stream cannot progress");
    }
  }
  if (!member_done) throw FormatError(name, consumed, "gzip: truncated stream (no end of the last member)");
  return out;
}

}  // namespace evlink::fileio
