#include "evlink/fileio/hdf5.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <random>

#include "evlink/core/error.hpp"
#include "evlink/io/csv.hpp"
#include "testing/shared_data.hpp"

namespace evlink::fileio {
namespace {

constexpr const char* kSample = "prophesee/constructed_evt3_sample_ecf.hdf5";
constexpr const char* kReference = "prophesee/reference/expelliarmus_evt3_sample.cd.csv.gz";

std::vector<Event> read_all(io::EventReader& r, std::size_t batch, std::vector<TriggerEvent>* triggers = nullptr) {
  std::vector<Event> all;
  std::vector<Event> buf(batch);
  while (const std::size_t n = r.read(buf, triggers)) all.insert(all.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
  return all;
}

std::vector<Event> reference_events(const std::filesystem::path& gz) {
  const std::string text = testing::read_file(gz);
  const auto r = io::open_csv_memory_reader(text, gz.string());
  return read_all(*r, 1 << 16);
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spill(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Byte offsets of the sample's ECF chunks, found by their headers: 16384 events in mode bit 0
// (the last one 6604), followed by the chunk's first timestamp. Offsets within the HDF5 file
// are the library's business; searching keeps the test independent of them.
std::vector<std::size_t> chunk_offsets(const std::string& file, const std::vector<Event>& ref) {
  std::vector<std::size_t> out;
  for (std::size_t first = 0; first < ref.size(); first += 16384) {
    const auto n = static_cast<std::uint32_t>(std::min<std::size_t>(16384, ref.size() - first));
    std::string pattern;
    const std::uint32_t header = (n << 2) | 1u;
    for (int i = 0; i < 4; ++i) pattern.push_back(static_cast<char>((header >> (8 * i)) & 0xFF));
    const auto t0 = static_cast<std::uint64_t>(ref[first].t);
    for (int i = 0; i < 8; ++i) pattern.push_back(static_cast<char>((t0 >> (8 * i)) & 0xFF));
    const std::size_t at = file.find(pattern);
    if (at != std::string::npos) out.push_back(at);
  }
  return out;
}

TEST(Hdf5, SampleMatchesTheReferenceDecode) {
  EVLINK_REQUIRE_SHARED(path, kSample);
  EVLINK_REQUIRE_SHARED(ref_path, kReference);
  const auto ref = reference_events(ref_path);
  ASSERT_EQ(ref.size(), 219596u);

  const auto r = open_hdf5_reader(path);
  EXPECT_EQ(r->info().format, io::Format::kHdf5);
  EXPECT_EQ(r->info().geometry, kEvk4Geometry);
  EXPECT_EQ(r->info().header.at("version"), "1.0");
  EXPECT_EQ(r->info().header.at("format"), "EVT3;height=720;width=1280");
  EXPECT_EQ(r->info().header.at("CD/indexes:offset"), "-11718656");
  std::vector<TriggerEvent> triggers;
  const auto events = read_all(*r, 5000, &triggers);
  ASSERT_EQ(events.size(), ref.size());
  for (std::size_t i = 0; i < ref.size(); ++i) {
    ASSERT_EQ(events[i], ref[i]) << "event " << i;
  }
  EXPECT_TRUE(triggers.empty());
  EXPECT_EQ(r->stats().words, ref.size());
  EXPECT_EQ(r->stats().out_of_bounds + r->stats().time_backwards, 0u);

  // Batch sizes across and inside chunk boundaries give the same stream.
  for (const std::size_t batch : {std::size_t{1} << 20, std::size_t{16384}, std::size_t{16385}, std::size_t{999}}) {
    const auto again = open_hdf5_reader(path);
    EXPECT_TRUE(read_all(*again, batch) == ref) << "batch " << batch;
  }
  // No time_shift attribute: shifting changes nothing.
  const auto shifted = open_hdf5_reader(path, io::ReadOptions{.time_shift = true});
  EXPECT_TRUE(read_all(*shifted, 50000) == ref);
}

TEST(Hdf5, SampleIndexesAreAsDocumented) {
  EVLINK_REQUIRE_SHARED(path, kSample);
  const Hdf5Indexes idx = read_hdf5_cd_indexes(path);
  const std::vector<Hdf5IndexEntry> expected = {{0, -1}, {0, 0}, {51066, 2000}, {102061, 4000}, {151545, 6000}, {200532, 8000}};
  EXPECT_EQ(idx.entries, expected);
  EXPECT_EQ(idx.offset, "-11718656");
}

TEST(Hdf5, CorruptChunksAreFormatErrorsAtTheChunk) {
  EVLINK_REQUIRE_SHARED(path, kSample);
  EVLINK_REQUIRE_SHARED(ref_path, kReference);
  const auto ref = reference_events(ref_path);
  const std::string good = slurp(path);
  const auto offsets = chunk_offsets(good, ref);
  ASSERT_EQ(offsets.size(), 14u);
  const auto dir = testing::temp_dir("hdf5_bad");
  const auto bad_path = dir / "bad.hdf5";

  auto expect_chunk_error = [&](const std::string& bytes, std::size_t chunk_offset, const std::string& needle) {
    spill(bad_path, bytes);
    const auto r = open_hdf5_reader(bad_path);
    try {
      (void)read_all(*r, 100000);
      ADD_FAILURE() << "no error for " << needle;
    } catch (const FormatError& e) {
      EXPECT_EQ(e.file(), bad_path.string());
      EXPECT_GE(e.offset(), chunk_offset) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  // The 3rd chunk claims one event less than the dataset's chunk holds.
  std::string fewer = good;
  for (std::size_t i = 0; i < 4; ++i) fewer[offsets[2] + i] = static_cast<char>((((16383u << 2) | 1u) >> (8 * i)) & 0xFF);
  expect_chunk_error(fewer, offsets[2], "holds 16383 events");
  // The 5th chunk claims the packed (y, x, p) layout: its sections no longer fit.
  std::string mode = good;
  mode[offsets[4]] = static_cast<char>(mode[offsets[4]] | 2);
  expect_chunk_error(mode, offsets[4], "ECF");

  // Random damage inside chunk bodies: an error or a full-length stream, never a crash.
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 40; ++trial) {
    std::string damaged = good;
    const std::size_t c = offsets[rng() % offsets.size()];
    for (int k = 0; k < 3; ++k) damaged[c + 12 + rng() % 3000] = static_cast<char>(rng());
    spill(bad_path, damaged);
    try {
      const auto r = open_hdf5_reader(bad_path);
      EXPECT_EQ(read_all(*r, 100000).size(), ref.size());
    } catch (const FormatError&) {
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(Hdf5, TruncatedAndForeignFilesAreTypedErrors) {
  EVLINK_REQUIRE_SHARED(path, kSample);
  const std::string good = slurp(path);
  const auto dir = testing::temp_dir("hdf5_trunc");
  const auto cut_path = dir / "cut.hdf5";
  for (const std::size_t cut : {std::size_t{0}, std::size_t{7}, std::size_t{600}, std::size_t{9000},
                                good.size() / 2, good.size() - 1000, good.size() - 1}) {
    spill(cut_path, good.substr(0, cut));
    try {
      const auto r = open_hdf5_reader(cut_path);
      (void)read_all(*r, 100000);
      ADD_FAILURE() << "cut at " << cut << " read without error";
    } catch (const FormatError& e) {
      EXPECT_EQ(e.file(), cut_path.string());
    }
  }
  spill(dir / "text.hdf5", "x,y,p,t\n");
  EXPECT_THROW((void)open_hdf5_reader(dir / "text.hdf5"), FormatError);
  EXPECT_THROW((void)open_hdf5_reader(dir / "missing.hdf5"), IoError);
  EXPECT_THROW((void)read_hdf5_cd_indexes(dir / "missing.hdf5"), IoError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace evlink::fileio
