// Whole-file reads and atomic writes for the testbed's outputs (reports, results, run files).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace evlink::testbed {

/// Writes bytes to `path` through a temporary file in the same directory and a rename, so a
/// reader never sees a partial file. Creates the parent directory. Throws IoError.
void write_file_atomically(const std::filesystem::path& path, std::string_view bytes);

/// The whole file as bytes. Throws IoError.
[[nodiscard]] std::string read_whole_file(const std::filesystem::path& path);

}  // namespace evlink::testbed
