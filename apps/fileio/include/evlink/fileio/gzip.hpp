// Whole-file reading that looks through gzip compression (e.g. the `.csv.gz` pooled beacon files).
#pragma once

#include <filesystem>
#include <string>

namespace evlink::fileio {

/// The contents of `path`, gunzipped when the file starts with the gzip magic bytes (1f 8b),
/// whatever its extension; other files are returned as they are. Concatenated gzip members are
/// decoded one after the other, as gzip(1) does. Throws IoError when the file cannot be read and
/// FormatError (file, byte offset in the compressed file) for corrupt or truncated gzip data.
[[nodiscard]] std::string read_maybe_gzip(const std::filesystem::path& path);

}  // namespace evlink::fileio
