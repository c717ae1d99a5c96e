#include "evlink/fileio/gzip.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <fstream>
#include <random>

#include "evlink/core/error.hpp"
#include "testing/shared_data.hpp"

namespace evlink::fileio {
namespace {

void spill(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// One gzip member holding `text` (written with zlib's own gzip writer).
std::string gzip(const std::string& text, const std::filesystem::path& scratch) {
  gzFile f = gzopen(scratch.c_str(), "wb9");
  if (f == nullptr) throw std::runtime_error("gzopen failed");
  if (!text.empty()) gzwrite(f, text.data(), static_cast<unsigned>(text.size()));
  gzclose(f);
  std::ifstream in(scratch, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string random_text(std::uint64_t seed, std::size_t size) {
  std::mt19937_64 rng(seed);
  std::string s(size, '\0');
  for (auto& c : s) c = static_cast<char>((rng() % 4 == 0) ? rng() : '0' + rng() % 10);
  return s;
}

TEST(Gzip, PlainFilesAreReturnedAsTheyAre) {
  const auto dir = testing::temp_dir("gz_plain");
  for (const std::string& s : {std::string(), std::string("\x1f"), std::string("a\0b", 3), random_text(1, 300'000)}) {
    spill(dir / "f.csv", s);
    EXPECT_EQ(read_maybe_gzip(dir / "f.csv"), s);
  }
  std::filesystem::remove_all(dir);
}

TEST(Gzip, CompressedFilesAreInflatedWhateverTheirName) {
  const auto dir = testing::temp_dir("gz_rt");
  for (const std::size_t size : {std::size_t{0}, std::size_t{1}, std::size_t{70'000}, std::size_t{1'000'000}}) {
    const std::string text = random_text(size, size);
    spill(dir / "f.bin", gzip(text, dir / "scratch.gz"));
    EXPECT_EQ(read_maybe_gzip(dir / "f.bin"), text) << size;
  }
  // Concatenated members read as one text, as gzip -d does.
  const std::string a = random_text(7, 100'000);
  const std::string b = random_text(8, 5'000);
  spill(dir / "two.gz", gzip(a, dir / "s1.gz") + gzip(b, dir / "s2.gz"));
  EXPECT_EQ(read_maybe_gzip(dir / "two.gz"), a + b);
  std::filesystem::remove_all(dir);
}

TEST(Gzip, TruncatedOrCorruptStreamsAreFormatErrors) {
  const auto dir = testing::temp_dir("gz_bad");
  const std::string packed = gzip(random_text(3, 200'000), dir / "scratch.gz");
  for (std::size_t cut = 2; cut < packed.size(); cut += packed.size() / 37) {
    spill(dir / "cut.gz", packed.substr(0, cut));
    try {
      (void)read_maybe_gzip(dir / "cut.gz");
      ADD_FAILURE() << "cut at " << cut;
    } catch (const FormatError& e) {
      EXPECT_EQ(e.file(), (dir / "cut.gz").string());
      EXPECT_LE(e.offset(), cut);
    }
  }
  std::string flipped = packed;
  flipped[packed.size() / 2] = static_cast<char>(flipped[packed.size() / 2] ^ 0x55);
  spill(dir / "flip.gz", flipped);
  EXPECT_THROW((void)read_maybe_gzip(dir / "flip.gz"), FormatError);
  spill(dir / "tail.gz", packed + "garbage");
  EXPECT_THROW((void)read_maybe_gzip(dir / "tail.gz"), FormatError);
  EXPECT_THROW((void)read_maybe_gzip(dir / "missing.gz"), IoError);
  std::filesystem::remove_all(dir);
}

TEST(Gzip, RealBeaconFileMatchesTheTestHelper) {
  EVLINK_REQUIRE_SHARED(path, "wang2022/3125hz_30m.csv.gz");
  const std::string text = read_maybe_gzip(path);
  EXPECT_EQ(text, testing::read_file(path));
  EXPECT_EQ(text.rfind("# t_us,p", 0), 0u);
}

}  // namespace
}  // namespace evlink::fileio
