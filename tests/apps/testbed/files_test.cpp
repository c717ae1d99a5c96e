// Whole-file reads and atomic writes: contents round-trip, replacing keeps no temporary behind,
// failures are IoErrors and leave the old file intact.
#include "evlink/testbed/files.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "evlink/core/error.hpp"
#include "testing/shared_data.hpp"

namespace evlink::testbed {
namespace {

namespace fs = std::filesystem;

std::size_t entries(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

TEST(Files, WriteThenReadRoundTripsArbitraryBytesAndLeavesNoTemporary) {
  const fs::path dir = evlink::testing::temp_dir("files_rt");
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    std::string bytes(rng() % 5000, '\0');
    for (char& c : bytes) c = static_cast<char>(rng() & 0xFF);
    write_file_atomically(dir / "sub" / "f.bin", bytes);  // creates sub/ the first time
    ASSERT_EQ(read_whole_file(dir / "sub" / "f.bin"), bytes);
    ASSERT_EQ(entries(dir / "sub"), 1u) << "a temporary file was left behind";
  }
}

TEST(Files, AFailedWriteIsAnIoErrorAndKeepsTheOldFile) {
  const fs::path dir = evlink::testing::temp_dir("files_fail");
  write_file_atomically(dir / "keep.txt", "old");
  fs::create_directories(dir / "keep.txt.dir");
  // The target is an existing directory: the rename cannot replace it.
  EXPECT_THROW(write_file_atomically(dir / "keep.txt.dir", "new"), IoError);
  EXPECT_EQ(read_whole_file(dir / "keep.txt"), "old");
  EXPECT_EQ(entries(dir), 2u);
  EXPECT_THROW((void)read_whole_file(dir / "missing.txt"), IoError);
}

}  // namespace
}  // namespace evlink::testbed
