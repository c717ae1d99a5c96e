// Access to the real recordings in ../shared/data (not part of the repository). Tests that need
// them call EVLINK_REQUIRE_SHARED(path) and are skipped, with a message, when they are absent.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <gtest/gtest.h>

namespace evlink::testing {

/// The shared/ folder: $EVLINK_SHARED if set, else <source>/../shared; nullopt when absent.
[[nodiscard]] std::optional<std::filesystem::path> shared_dir();

/// shared_dir()/data/<relative>, or nullopt when the file is absent.
[[nodiscard]] std::optional<std::filesystem::path> shared_file(const std::string& relative);

/// Whole contents of a file (gunzipped when it ends in .gz).
[[nodiscard]] std::string read_file(const std::filesystem::path& path);

/// A fresh empty directory under the system temp dir, unique per call.
[[nodiscard]] std::filesystem::path temp_dir(const std::string& tag);

}  // namespace evlink::testing

/// Declares `var` as the path of shared/data/<relative>, or skips the test when it is absent.
#define EVLINK_REQUIRE_SHARED(var, relative)                                              \
  const auto var##_opt = ::evlink::testing::shared_file(relative);                        \
  if (!var##_opt) GTEST_SKIP() << "shared data not found: " << (relative)                 \
                               << " (set EVLINK_SHARED to the shared/ folder)";           \
  const std::filesystem::path var = *var##_opt
