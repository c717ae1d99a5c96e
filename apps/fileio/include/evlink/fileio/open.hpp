// Opening any supported event file by name: picks the format from the extension (or the
// caller's override) and, for .raw, from the file's own header.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>

#include "evlink/io/event_stream.hpp"

namespace evlink::fileio {

/// Format implied by a path's extension: .raw -> EVT3 (the header decides on reading),
/// .dat, .csv, .hdf5/.h5. Throws evlink::Error for an unknown extension.
[[nodiscard]] io::Format format_from_path(const std::filesystem::path& path);

/// Parses a --format value ("evt3", "evt2", "evt21", "dat", "csv", "hdf5").
[[nodiscard]] io::Format parse_format(const std::string& name);

/// Opens a reader. For .raw files the header's format wins over `format`.
[[nodiscard]] std::unique_ptr<io::EventReader> open_reader(const std::filesystem::path& path,
                                                           const io::ReadOptions& options = {},
                                                           std::optional<io::Format> format = std::nullopt);

/// Opens a writer for `format` (HDF5 is read-only).
[[nodiscard]] std::unique_ptr<io::EventWriter> open_writer(const std::filesystem::path& path, io::Format format,
                                                           Geometry geometry);

}  // namespace evlink::fileio
