#include "evlink/fileio/open.hpp"

#include <algorithm>
#include <cctype>
#include <string>

#include "evlink/core/error.hpp"
#include "evlink/fileio/hdf5.hpp"
#include "evlink/io/csv.hpp"
#include "evlink/io/dat.hpp"
#include "evlink/io/raw.hpp"

namespace evlink::fileio {

namespace {
std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}
}  // namespace

io::Format format_from_path(const std::filesystem::path& path) {
  const std::string ext = lower(path.extension().string());
  if (ext == ".raw") return io::Format::kEvt3;
  if (ext == ".dat") return io::Format::kDat;
  if (ext == ".csv") return io::Format::kCsv;
  if (ext == ".hdf5" || ext == ".h5") return io::Format::kHdf5;
  throw Error(path.string() + ": unknown event file extension '" + ext +
              "' (expected .raw, .dat, .csv, .hdf5; or give --format)");
}

io::Format parse_format(const std::string& name) {
  const std::string n = lower(name);
  if (n == "evt3" || n == "evt3.0") return io::Format::kEvt3;
  if (n == "evt2" || n == "evt2.0") return io::Format::kEvt2;
  if (n == "evt21" || n == "evt2.1") return io::Format::kEvt21;
  if (n == "dat") return io::Format::kDat;
  if (n == "csv") return io::Format::kCsv;
  if (n == "hdf5" || n == "h5") return io::Format::kHdf5;
  throw Error("unknown format '" + name + "' (expected evt3, evt2, evt21, dat, csv or hdf5)");
}

std::unique_ptr<io::EventReader> open_reader(const std::filesystem::path& path, const io::ReadOptions& options,
                                             std::optional<io::Format> format) {
  const io::Format f = format ? *format : format_from_path(path);
  switch (f) {
    case io::Format::kEvt3:
    case io::Format::kEvt2:
    case io::Format::kEvt21: return io::open_raw_reader(path, options);
    case io::Format::kDat: return io::open_dat_reader(path, options);
    case io::Format::kCsv: return io::open_csv_reader(path, options);
    case io::Format::kHdf5: return open_hdf5_reader(path, options);
  }
  throw Error("unsupported format");
}

std::unique_ptr<io::EventWriter> open_writer(const std::filesystem::path& path, io::Format format,
                                             Geometry geometry) {
  switch (format) {
    case io::Format::kEvt3:
    case io::Format::kEvt2:
    case io::Format::kEvt21: return io::open_raw_writer(path, format, geometry);
    case io::Format::kDat: return io::open_dat_writer(path, geometry);
    case io::Format::kCsv: return io::open_csv_writer(path, geometry);
    case io::Format::kHdf5:
      throw Error(path.string() + ": writing HDF5 is not supported (read-only format); use .raw, .dat or .csv");
  }
  throw Error("unsupported format");
}

}  // namespace evlink::fileio
