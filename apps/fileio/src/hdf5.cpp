#include "evlink/fileio/hdf5.hpp"

#include "evlink/core/error.hpp"

#if defined(EVLINK_HAVE_HDF5) && EVLINK_HAVE_HDF5

#include <hdf5.h>

#include <algorithm>
#include <charconv>
#include <cstddef>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <map>
#include <string_view>

#include "evlink/io/ecf.hpp"

namespace evlink::fileio {

namespace {

constexpr H5Z_filter_t kEcfFilterId = 0x8ECF;
// Stored ECF bytes per event are far below this even for 64-bit time jumps on every event; a
// larger stored chunk is corrupt metadata, and the cap bounds what such a file makes us allocate.
constexpr hsize_t kMaxEcfBytesPerEvent = 64;
constexpr hsize_t kTriggerBlock = 4096;

// Owns one HDF5 identifier.
class Hid {
 public:
  using Closer = herr_t (*)(hid_t);
  Hid() = default;
  Hid(hid_t id, Closer closer) noexcept : id_(id), closer_(closer) {}
  Hid(Hid&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = H5I_INVALID_HID; }
  Hid& operator=(Hid&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      closer_ = o.closer_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  ~Hid() { reset(); }

  [[nodiscard]] hid_t get() const noexcept { return id_; }
  [[nodiscard]] bool valid() const noexcept { return id_ >= 0; }

 private:
  void reset() noexcept {
    if (id_ >= 0 && closer_ != nullptr) closer_(id_);
    id_ = H5I_INVALID_HID;
  }
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// libhdf5 prints a stack of diagnostics to stderr on every failed call; evlink reports its own
// one-line errors instead, so printing is off while evlink code calls into the library.
class QuietHdf5 {
 public:
  QuietHdf5() noexcept {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietHdf5(const QuietHdf5&) = delete;
  QuietHdf5& operator=(const QuietHdf5&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\0')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.remove_suffix(1);
  return s;
}

bool parse_u16(std::string_view s, std::uint16_t& v) noexcept {
  s = trim(s);
  unsigned n = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), n);
  if (ec != std::errc{} || p != s.data() + s.size() || n == 0 || n > 65535) return false;
  v = static_cast<std::uint16_t>(n);
  return true;
}

// "1280x720", or "EVT3;height=720;width=1280".
Geometry geometry_from(const std::map<std::string, std::string>& attrs) {
  Geometry g;
  if (const auto it = attrs.find("geometry"); it != attrs.end()) {
    const std::string_view s = it->second;
    const std::size_t xpos = s.find('x');
    if (xpos != std::string_view::npos && parse_u16(s.substr(0, xpos), g.width) &&
        parse_u16(s.substr(xpos + 1), g.height)) {
      return g;
    }
    g = {};
  }
  if (const auto it = attrs.find("format"); it != attrs.end()) {
    std::string_view s = it->second;
    while (!s.empty()) {
      const std::size_t semi = s.find(';');
      const std::string_view item = s.substr(0, semi);
      s = semi == std::string_view::npos ? std::string_view{} : s.substr(semi + 1);
      const std::size_t eq = item.find('=');
      if (eq == std::string_view::npos) continue;
      const std::string_view key = trim(item.substr(0, eq));
      std::uint16_t v = 0;
      if (!parse_u16(item.substr(eq + 1), v)) continue;
      if (key == "width") g.width = v;
      if (key == "height") g.height = v;
    }
    if (g.known()) return g;
  }
  return {};
}

// H5Aiterate2 callback: appends each attribute name to a std::vector<std::string>. It must not
// throw through libhdf5's C frames, so allocation failure stops the iteration instead.
herr_t collect_name(hid_t /*location*/, const char* name, const H5A_info_t* /*info*/, void* names) noexcept {
  try {
    static_cast<std::vector<std::string>*>(names)->emplace_back(name);
    return 0;
  } catch (...) {
    return -1;
  }
}

class Hdf5File {
 public:
  explicit Hdf5File(const std::filesystem::path& path) : name_(path.string()) {
    // Tell "cannot read" (IoError) from "not readable as HDF5" (FormatError) before libhdf5,
    // which reports both the same way.
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec) || !std::ifstream(path, std::ios::binary)) {
      throw IoError(name_ + ": cannot open for reading");
    }
    if (H5Fis_hdf5(name_.c_str()) <= 0) fail("not an HDF5 file (no HDF5 signature)");
    file_ = Hid(H5Fopen(name_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    if (!file_.valid()) fail("libhdf5 cannot open the file (truncated or damaged)");
  }

  [[noreturn]] void fail(const std::string& what, std::uint64_t offset = 0) const {
    throw FormatError(name_, offset, "HDF5: " + what);
  }

  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  [[nodiscard]] hid_t id() const noexcept { return file_.get(); }

  [[nodiscard]] bool has(const char* path) const noexcept {
    // H5Lexists checks one link at a time, so check the group before the dataset.
    std::string so_far;
    std::string_view rest(path);
    while (!rest.empty()) {
      if (rest.front() == '/') {
        so_far += '/';
        rest.remove_prefix(1);
        continue;
      }
      const std::size_t slash = rest.find('/');
      so_far += std::string(rest.substr(0, slash));
      rest = slash == std::string_view::npos ? std::string_view{} : rest.substr(slash);
      if (H5Lexists(file_.get(), so_far.c_str(), H5P_DEFAULT) <= 0) return false;
    }
    return true;
  }

  [[nodiscard]] Hid open_dataset(const char* path) const {
    Hid d(H5Dopen2(file_.get(), path, H5P_DEFAULT), H5Dclose);
    if (!d.valid()) fail(std::string("cannot open dataset ") + path);
    return d;
  }

  // Number of elements of a 1-D dataset.
  [[nodiscard]] hsize_t extent(hid_t dset, const char* path) const {
    Hid space(H5Dget_space(dset), H5Sclose);
    if (!space.valid() || H5Sget_simple_extent_ndims(space.get()) != 1) fail(std::string(path) + " is not 1-D");
    hsize_t dims = 0;
    if (H5Sget_simple_extent_dims(space.get(), &dims, nullptr) < 0) fail(std::string("cannot size ") + path);
    return dims;
  }

  // Reads `count` elements from `start` of a 1-D dataset into buf, converting to mem_type.
  void read_block(hid_t dset, hid_t mem_type, hsize_t start, hsize_t count, void* buf, const char* path) const {
    Hid fspace(H5Dget_space(dset), H5Sclose);
    Hid mspace(H5Screate_simple(1, &count, nullptr), H5Sclose);
    if (!fspace.valid() || !mspace.valid() ||
        H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, &start, nullptr, &count, nullptr) < 0 ||
        H5Dread(dset, mem_type, mspace.get(), fspace.get(), H5P_DEFAULT, buf) < 0) {
      fail("cannot read " + std::to_string(count) + " elements of " + path + " from element " + std::to_string(start));
    }
  }

  // Checks that a dataset's compound type has the named members.
  void require_members(hid_t dset, std::initializer_list<const char*> names, const char* path) const {
    Hid type(H5Dget_type(dset), H5Tclose);
    if (!type.valid() || H5Tget_class(type.get()) != H5T_COMPOUND) fail(std::string(path) + " is not a compound dataset");
    for (const char* n : names) {
      if (H5Tget_member_index(type.get(), n) < 0) fail(std::string(path) + " has no member '" + n + "'");
    }
  }

  // Root attributes: strings as is, integers and floats as decimal text, others skipped.
  [[nodiscard]] std::map<std::string, std::string> root_attributes() const {
    Hid root(H5Gopen2(file_.get(), "/", H5P_DEFAULT), H5Gclose);
    if (!root.valid()) fail("cannot open the root group");
    std::vector<std::string> names;
    hsize_t idx = 0;
    if (H5Aiterate2(root.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, collect_name, &names) < 0) {
      fail("cannot list the root attributes");
    }
    std::map<std::string, std::string> out;
    for (const std::string& key : names) {
      Hid attr(H5Aopen(root.get(), key.c_str(), H5P_DEFAULT), H5Aclose);
      if (!attr.valid()) fail("cannot open root attribute '" + key + "'");
      std::string value;
      if (attribute_text(attr.get(), value)) out[key] = std::move(value);
    }
    return out;
  }

  // Reads a scalar string/integer/float attribute as text; false for other kinds.
  bool attribute_text(hid_t attr, std::string& value) const {
    Hid type(H5Aget_type(attr), H5Tclose);
    Hid space(H5Aget_space(attr), H5Sclose);
    if (!type.valid() || !space.valid()) fail("cannot read an attribute's type");
    if (H5Sget_simple_extent_type(space.get()) != H5S_SCALAR) return false;
    switch (H5Tget_class(type.get())) {
      case H5T_STRING: {
        if (H5Tis_variable_str(type.get()) > 0) {
          Hid mem(H5Tcopy(H5T_C_S1), H5Tclose);
          char* s = nullptr;
          if (!mem.valid() || H5Tset_size(mem.get(), H5T_VARIABLE) < 0 ||
              H5Tset_cset(mem.get(), H5Tget_cset(type.get())) < 0 || H5Aread(attr, mem.get(), &s) < 0) {
            fail("cannot read a string attribute");
          }
          value = s != nullptr ? s : "";
          H5free_memory(s);
        } else {
          const std::size_t size = H5Tget_size(type.get());
          std::string buf(size, '\0');
          if (size != 0 && H5Aread(attr, type.get(), buf.data()) < 0) fail("cannot read a string attribute");
          value = std::string(trim(buf));
        }
        return true;
      }
      case H5T_INTEGER: {
        long long v = 0;
        if (H5Aread(attr, H5T_NATIVE_LLONG, &v) < 0) fail("cannot read an integer attribute");
        value = std::to_string(v);
        return true;
      }
      case H5T_FLOAT: {
        double v = 0;
        if (H5Aread(attr, H5T_NATIVE_DOUBLE, &v) < 0) fail("cannot read a float attribute");
        value = std::to_string(v);
        return true;
      }
      default: return false;
    }
  }

  // The text of a dataset's string attribute, or "" when absent.
  [[nodiscard]] std::string dataset_attribute(hid_t dset, const char* name) const {
    if (H5Aexists(dset, name) <= 0) return {};
    Hid attr(H5Aopen(dset, name, H5P_DEFAULT), H5Aclose);
    if (!attr.valid()) fail(std::string("cannot open attribute ") + name);
    std::string value;
    attribute_text(attr.get(), value);
    return value;
  }

 private:
  std::string name_;
  Hid file_;
};

Hid event_mem_type() {
  Hid t(H5Tcreate(H5T_COMPOUND, sizeof(Event)), H5Tclose);
  if (!t.valid() || H5Tinsert(t.get(), "x", offsetof(Event, x), H5T_NATIVE_UINT16) < 0 ||
      H5Tinsert(t.get(), "y", offsetof(Event, y), H5T_NATIVE_UINT16) < 0 ||
      H5Tinsert(t.get(), "p", offsetof(Event, p), H5T_NATIVE_INT16) < 0 ||
      H5Tinsert(t.get(), "t", offsetof(Event, t), H5T_NATIVE_INT64) < 0) {
    throw Error("HDF5: cannot build the event memory type");
  }
  return t;
}

Hid trigger_mem_type() {
  Hid t(H5Tcreate(H5T_COMPOUND, sizeof(TriggerEvent)), H5Tclose);
  if (!t.valid() || H5Tinsert(t.get(), "p", offsetof(TriggerEvent, p), H5T_NATIVE_INT16) < 0 ||
      H5Tinsert(t.get(), "t", offsetof(TriggerEvent, t), H5T_NATIVE_INT64) < 0 ||
      H5Tinsert(t.get(), "id", offsetof(TriggerEvent, id), H5T_NATIVE_INT16) < 0) {
    throw Error("HDF5: cannot build the trigger memory type");
  }
  return t;
}

class Hdf5Reader final : public io::EventReader {
 public:
  Hdf5Reader(const std::filesystem::path& path, const io::ReadOptions& options)
      : file_(path), event_type_(event_mem_type()) {
    info_.format = io::Format::kHdf5;
    info_.header = file_.root_attributes();
    info_.geometry = geometry_from(info_.header);
    if (options.time_shift) {
      if (const auto it = info_.header.find("time_shift"); it != info_.header.end()) {
        const std::string_view s = trim(it->second);
        const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), shift_);
        if (ec != std::errc{} || p != s.data() + s.size()) {
          file_.fail("root attribute time_shift '" + it->second + "' is not an integer (us)");
        }
      }
    }
    open_cd();
    if (file_.has("/EXT_TRIGGER/events")) {
      triggers_ = file_.open_dataset("/EXT_TRIGGER/events");
      file_.require_members(triggers_.get(), {"p", "t", "id"}, "/EXT_TRIGGER/events");
      trigger_count_ = file_.extent(triggers_.get(), "/EXT_TRIGGER/events");
      trigger_type_ = trigger_mem_type();
    }
    if (file_.has("/CD/indexes")) {
      Hid idx = file_.open_dataset("/CD/indexes");
      const std::string offset = file_.dataset_attribute(idx.get(), "offset");
      if (!offset.empty()) info_.header["CD/indexes:offset"] = offset;
    }
  }

  [[nodiscard]] const io::StreamInfo& info() const noexcept override { return info_; }
  [[nodiscard]] const io::DecodeStats& stats() const noexcept override { return stats_; }

  std::size_t read(std::span<Event> out, std::vector<TriggerEvent>* triggers) override {
    const QuietHdf5 quiet;
    std::size_t n = 0;
    const bool check_bounds = info_.geometry.known();
    while (n < out.size()) {
      if (pos_ == block_.size()) {
        if (next_ >= total_) break;
        load_block();
        continue;
      }
      const std::size_t take = std::min(block_.size() - pos_, out.size() - n);
      for (std::size_t i = 0; i < take; ++i) {
        Event e = block_[pos_ + i];
        e.t -= shift_;
        if (check_bounds && !info_.geometry.contains(e.x, e.y)) {
          ++stats_.out_of_bounds;
          continue;
        }
        if (have_last_ && e.t < last_t_) ++stats_.time_backwards;
        last_t_ = e.t;
        have_last_ = true;
        out[n++] = e;
      }
      pos_ += take;
    }
    if (triggers != nullptr && triggers_.valid()) {
      const bool at_end = n == 0;
      pull_triggers(*triggers, at_end);
    }
    return n;
  }

 private:
  void open_cd() {
    if (!file_.has("/CD/events")) file_.fail("no /CD/events dataset (not a Metavision event file)");
    cd_ = file_.open_dataset("/CD/events");
    file_.require_members(cd_.get(), {"x", "y", "p", "t"}, "/CD/events");
    total_ = file_.extent(cd_.get(), "/CD/events");
    file_type_ = Hid(H5Dget_type(cd_.get()), H5Tclose);
    if (!file_type_.valid()) file_.fail("cannot read the type of /CD/events");

    Hid plist(H5Dget_create_plist(cd_.get()), H5Pclose);
    if (!plist.valid()) file_.fail("cannot read the creation properties of /CD/events");
    const int nfilters = H5Pget_nfilters(plist.get());
    for (int i = 0; i < nfilters; ++i) {
      unsigned flags = 0;
      std::size_t nvalues = 0;
      unsigned config = 0;
      if (H5Pget_filter2(plist.get(), static_cast<unsigned>(i), &flags, &nvalues, nullptr, 0, nullptr, &config) ==
          kEcfFilterId) {
        ecf_ = true;
      }
    }
    if (ecf_) {
      // The raw chunk bytes are ECF only when ECF is the whole pipeline.
      if (nfilters != 1) file_.fail("/CD/events combines ECF with other filters (unsupported)");
      if (H5Pget_layout(plist.get()) != H5D_CHUNKED || H5Pget_chunk(plist.get(), 1, &chunk_) != 1 || chunk_ == 0 ||
          chunk_ > io::kEcfMaxEvents) {
        file_.fail("ECF-compressed /CD/events must be 1-D chunked with at most " +
                   std::to_string(io::kEcfMaxEvents) + " events per chunk");
      }
    } else {
      // Read through libhdf5 (which applies deflate etc.): chunk-sized blocks when chunked.
      hsize_t dim = 0;
      if (H5Pget_layout(plist.get()) == H5D_CHUNKED && H5Pget_chunk(plist.get(), 1, &dim) == 1 && dim != 0) {
        chunk_ = dim;
      } else {
        chunk_ = 16384;
      }
    }
  }

  void load_block() {
    const hsize_t start = next_;
    const hsize_t count = std::min<hsize_t>(chunk_, total_ - start);
    block_.clear();
    pos_ = 0;
    if (ecf_) {
      load_ecf_chunk(start, count);
    } else {
      block_.resize(static_cast<std::size_t>(count));
      file_.read_block(cd_.get(), event_type_.get(), start, count, block_.data(), "/CD/events");
    }
    stats_.words += count;
    next_ = start + count;
  }

  void load_ecf_chunk(hsize_t start, hsize_t count) {
    const std::string chunk_name = "ECF chunk at event " + std::to_string(start);
    unsigned filter_mask = 0;
    haddr_t addr = HADDR_UNDEF;
    hsize_t bytes = 0;
    if (H5Dget_chunk_info_by_coord(cd_.get(), &start, &filter_mask, &addr, &bytes) < 0) {
      file_.fail("cannot locate the " + chunk_name);
    }
    if (addr == HADDR_UNDEF || bytes == 0) file_.fail(chunk_name + " is missing (never written)");
    const std::uint64_t where = addr;
    const bool filtered = (filter_mask & 1u) == 0;
    const hsize_t type_size = H5Tget_size(file_type_.get());
    const hsize_t limit = filtered ? count * kMaxEcfBytesPerEvent + 64 : std::max<hsize_t>(chunk_ * type_size, 1);
    if (bytes > limit) file_.fail(chunk_name + ": " + std::to_string(bytes) + " stored bytes is implausible", where);
    raw_.resize(static_cast<std::size_t>(std::max<hsize_t>(bytes, chunk_ * std::max<hsize_t>(type_size, sizeof(Event)))));
    std::uint32_t read_mask = 0;
    if (H5Dread_chunk(cd_.get(), H5P_DEFAULT, &start, &read_mask, raw_.data()) < 0) {
      file_.fail("cannot read the " + chunk_name, where);
    }
    if (filtered) {
      const std::span<const std::uint8_t> buf(raw_.data(), static_cast<std::size_t>(bytes));
      const io::EcfHeader h = io::ecf_read_header(buf, file_.name(), where);
      if (h.events != count) {
        file_.fail(chunk_name + " holds " + std::to_string(h.events) + " events, the dataset says " +
                       std::to_string(count),
                   where);
      }
      block_.reserve(static_cast<std::size_t>(count));
      io::ecf_decode(buf, block_, file_.name(), where);
    } else {
      // The filter was skipped for this chunk: the bytes are the file's compound type.
      if (bytes < count * type_size) file_.fail(chunk_name + " is shorter than its events", where);
      if (H5Tconvert(file_type_.get(), event_type_.get(), static_cast<std::size_t>(count), raw_.data(), nullptr,
                     H5P_DEFAULT) < 0) {
        file_.fail("cannot convert the unfiltered " + chunk_name, where);
      }
      block_.resize(static_cast<std::size_t>(count));
      const auto* src = reinterpret_cast<const std::uint8_t*>(raw_.data());
      for (std::size_t i = 0; i < block_.size(); ++i) {
        Event e;
        std::memcpy(&e, src + i * sizeof(Event), sizeof(Event));
        e.reserved = 0;
        block_[i] = e;
      }
    }
  }

  // Appends the triggers up to the last CD time returned (all of them at the end of the stream).
  void pull_triggers(std::vector<TriggerEvent>& out, bool all) {
    for (;;) {
      while (trigger_pos_ < trigger_block_.size()) {
        TriggerEvent tr = trigger_block_[trigger_pos_];
        tr.t -= shift_;
        if (!all && (!have_last_ || tr.t > last_t_)) return;
        out.push_back(tr);
        ++trigger_pos_;
      }
      if (trigger_next_ >= trigger_count_) return;
      const hsize_t count = std::min(kTriggerBlock, trigger_count_ - trigger_next_);
      trigger_block_.assign(static_cast<std::size_t>(count), TriggerEvent{});
      file_.read_block(triggers_.get(), trigger_type_.get(), trigger_next_, count, trigger_block_.data(),
                       "/EXT_TRIGGER/events");
      trigger_next_ += count;
      trigger_pos_ = 0;
    }
  }

  Hdf5File file_;
  io::StreamInfo info_;
  io::DecodeStats stats_;
  Hid event_type_;
  Hid file_type_;
  Hid cd_;
  bool ecf_ = false;
  hsize_t chunk_ = 0;
  hsize_t total_ = 0;
  hsize_t next_ = 0;        // first event of the next block to load
  std::vector<Event> block_;  // the current decoded chunk
  std::size_t pos_ = 0;     // next event of block_ to return
  std::vector<std::uint8_t> raw_;  // stored bytes of the current chunk (reused)
  TimeUs shift_ = 0;
  TimeUs last_t_ = 0;
  bool have_last_ = false;

  Hid triggers_;
  Hid trigger_type_;
  hsize_t trigger_count_ = 0;
  hsize_t trigger_next_ = 0;
  std::vector<TriggerEvent> trigger_block_;
  std::size_t trigger_pos_ = 0;
};

}  // namespace

std::unique_ptr<io::EventReader> open_hdf5_reader(const std::filesystem::path& path, const io::ReadOptions& options) {
  const QuietHdf5 quiet;
  return std::make_unique<Hdf5Reader>(path, options);
}

Hdf5Indexes read_hdf5_cd_indexes(const std::filesystem::path& path) {
  const QuietHdf5 quiet;
  const Hdf5File file(path);
  Hdf5Indexes out;
  if (!file.has("/CD/indexes")) return out;
  const Hid d = file.open_dataset("/CD/indexes");
  file.require_members(d.get(), {"id", "ts"}, "/CD/indexes");
  const hsize_t n = file.extent(d.get(), "/CD/indexes");
  Hid mem(H5Tcreate(H5T_COMPOUND, sizeof(Hdf5IndexEntry)), H5Tclose);
  if (!mem.valid() || H5Tinsert(mem.get(), "id", offsetof(Hdf5IndexEntry, id), H5T_NATIVE_UINT64) < 0 ||
      H5Tinsert(mem.get(), "ts", offsetof(Hdf5IndexEntry, ts), H5T_NATIVE_INT64) < 0) {
    throw Error("HDF5: cannot build the index memory type");
  }
  out.entries.resize(static_cast<std::size_t>(n));
  if (n != 0) file.read_block(d.get(), mem.get(), 0, n, out.entries.data(), "/CD/indexes");
  out.offset = file.dataset_attribute(d.get(), "offset");
  return out;
}

}  // namespace evlink::fileio

#else  // built without libhdf5

namespace evlink::fileio {

std::unique_ptr<io::EventReader> open_hdf5_reader(const std::filesystem::path& /*path*/,
                                                  const io::ReadOptions& /*options*/) {
  throw Error("built without libhdf5");
}

Hdf5Indexes read_hdf5_cd_indexes(const std::filesystem::path& /*path*/) { throw Error("built without libhdf5"); }

}  // namespace evlink::fileio

#endif
