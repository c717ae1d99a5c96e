#include "../../../estimator/src/io/atomic_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "evlink/core/error.hpp"
#include "testing/shared_data.hpp"

namespace evlink::io {
namespace {

namespace fs = std::filesystem;

TEST(AtomicFile, CommitPublishesTheWholeFile) {
  const fs::path dir = evlink::testing::temp_dir("atomic");
  const fs::path p = dir / "out.bin";
  {
    AtomicFile f(p);
    EXPECT_EQ(f.path(), p);
    EXPECT_TRUE(fs::exists(f.partial_path()));
    EXPECT_FALSE(fs::exists(p));  // nothing under the final name while writing
    f.write("hello ", 6);
    f.write("world", 5);
    f.write(nullptr, 0);
    EXPECT_EQ(f.size(), 11u);
    f.commit();
    EXPECT_FALSE(fs::exists(f.partial_path()));
    EXPECT_THROW(f.write("x", 1), IoError);
    EXPECT_THROW(f.commit(), IoError);
  }
  EXPECT_EQ(evlink::testing::read_file(p), "hello world");
  fs::remove_all(dir);
}

TEST(AtomicFile, ReplacesAnExistingFileOnlyOnCommit) {
  const fs::path dir = evlink::testing::temp_dir("atomic");
  const fs::path p = dir / "out.bin";
  {
    AtomicFile f(p);
    f.write("old", 3);
    f.commit();
  }
  {
    AtomicFile f(p);
    f.write("new content", 11);
    EXPECT_EQ(evlink::testing::read_file(p), "old");
  }  // not committed: the old file stays, the partial one is gone
  EXPECT_EQ(evlink::testing::read_file(p), "old");
  EXPECT_FALSE(fs::exists(fs::path(p.string() + ".partial")));
  {
    AtomicFile f(p);
    f.write("new", 3);
    f.commit();
  }
  EXPECT_EQ(evlink::testing::read_file(p), "new");
  fs::remove_all(dir);
}

TEST(AtomicFile, UnwindingRemovesThePartialFile) {
  const fs::path dir = evlink::testing::temp_dir("atomic");
  const fs::path p = dir / "out.bin";
  try {
    AtomicFile f(p);
    f.write("abc", 3);
    throw std::runtime_error("conversion failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_FALSE(fs::exists(p));
  EXPECT_FALSE(fs::exists(fs::path(p.string() + ".partial")));
  fs::remove_all(dir);
}

TEST(AtomicFile, UncreatableFileIsAnIoError) {
  const fs::path dir = evlink::testing::temp_dir("atomic");
  EXPECT_THROW(AtomicFile(dir / "missing" / "out.bin"), IoError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace evlink::io
