#include "evlink/io/raw.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <deque>
#include <limits>
#include <string>
#include <vector>

#include "atomic_file.hpp"
#include "raw_words.hpp"
#include "evlink/core/error.hpp"
#include "evlink/io/evt2.hpp"
#include "evlink/io/evt21.hpp"
#include "evlink/io/evt3.hpp"
#include "evlink/io/raw_header.hpp"

namespace evlink::io {

namespace {

struct FileCloser {
  void operator()(std::FILE* f) const noexcept { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

// RAW words are little-endian on disk; only a big-endian host has anything to do.
template <class W>
void little_endian_to_host(std::span<W> words) noexcept {
  if constexpr (std::endian::native == std::endian::big) {
    for (W& w : words) w = detail::byte_swap(w);
  }
}

template <class W>
void write_words(AtomicFile& file, std::span<const W> words) {
  if constexpr (std::endian::native == std::endian::little) {
    file.write(words.data(), words.size_bytes());
  } else {
    std::array<W, 1024> tmp;
    for (std::size_t i = 0; i < words.size(); i += tmp.size()) {
      const std::size_t n = std::min(tmp.size(), words.size() - i);
      for (std::size_t k = 0; k < n; ++k) tmp[k] = detail::byte_swap(words[i + k]);
      file.write(tmp.data(), n * sizeof(W));
    }
  }
}

std::string io_message(const std::string& name, const char* action) {
  return name + ": cannot " + action + ": " + std::strerror(errno);
}

// ---------------------------------------------------------------------------------------------

template <class Decoder>
class RawReader final : public EventReader {
 public:
  using Word = typename Decoder::Word;

  RawReader(FilePtr file, std::string name, StreamInfo info, Decoder decoder, std::size_t buffer_bytes)
      : file_(std::move(file)),
        name_(std::move(name)),
        info_(std::move(info)),
        decoder_(std::move(decoder)),
        buf_(std::max<std::size_t>(1, buffer_bytes / sizeof(Word))) {}

  [[nodiscard]] const StreamInfo& info() const noexcept override { return info_; }
  [[nodiscard]] const DecodeStats& stats() const noexcept override { return stats_; }

  std::size_t read(std::span<Event> out, std::vector<TriggerEvent>* triggers) override {
    std::size_t n = drain_stage(out);
    while (n < out.size()) {
      if (pos_ == words_ && !refill()) break;
      std::span<Event> dst = out.subspan(n);
      // The decoders need kMinOutputSpace free slots; a smaller request is served from a
      // small staging buffer instead.
      const bool staged = dst.size() < Decoder::kMinOutputSpace;
      if (staged) {
        if (n > 0) break;
        dst = stage_;
      }
      std::size_t consumed = 0;
      const std::size_t k = decoder_.decode({buf_.data() + pos_, words_ - pos_}, dst, consumed, triggers);
      pos_ += consumed;
      if (staged) {
        stage_pos_ = 0;
        stage_end_ = k;
        n += drain_stage(out.subspan(n));
      } else {
        n += k;
      }
    }
    const std::uint64_t trailing = stats_.trailing_bytes;
    stats_ = decoder_.stats();
    stats_.trailing_bytes = trailing;
    return n;
  }

 private:
  std::size_t drain_stage(std::span<Event> out) noexcept {
    const std::size_t n = std::min(out.size(), stage_end_ - stage_pos_);
    std::copy_n(stage_.begin() + static_cast<std::ptrdiff_t>(stage_pos_), n, out.begin());
    stage_pos_ += n;
    return n;
  }

  // Reads the next chunk after the bytes of a partial word left over from the previous one.
  bool refill() {
    if (eof_) return false;
    auto* bytes = reinterpret_cast<unsigned char*>(buf_.data());
    if (carry_ > 0) std::memmove(bytes, bytes + words_ * sizeof(Word), carry_);
    const std::size_t want = buf_.size() * sizeof(Word) - carry_;
    const std::size_t got = std::fread(bytes + carry_, 1, want, file_.get());
    if (got < want) {
      if (std::ferror(file_.get()) != 0) throw IoError(io_message(name_, "read"));
      eof_ = true;
    }
    const std::size_t total = carry_ + got;
    words_ = total / sizeof(Word);
    carry_ = total % sizeof(Word);
    pos_ = 0;
    little_endian_to_host(std::span<Word>(buf_.data(), words_));
    if (eof_) {
      stats_.trailing_bytes = carry_;  // a file cut mid-word: the partial word is ignored
      carry_ = 0;
    }
    return words_ > 0;
  }

  FilePtr file_;
  std::string name_;
  StreamInfo info_;
  Decoder decoder_;
  std::vector<Word> buf_;
  std::size_t words_ = 0;  // whole words in buf_
  std::size_t pos_ = 0;    // next word to decode
  std::size_t carry_ = 0;  // bytes of an incomplete word after the whole words
  bool eof_ = false;
  std::array<Event, 2 * Decoder::kMinOutputSpace> stage_{};
  std::size_t stage_pos_ = 0;
  std::size_t stage_end_ = 0;
  DecodeStats stats_;
};

// ---------------------------------------------------------------------------------------------

template <class Encoder>
class RawWriter final : public EventWriter {
 public:
  RawWriter(const std::filesystem::path& path, Geometry geometry, Encoder encoder, const std::string& header)
      : file_(path), name_(path.string()), geometry_(geometry), encoder_(std::move(encoder)) {
    file_.write(header.data(), header.size());
  }

  void write(EventSpan events) override {
    if (closed_) throw Error(name_ + ": write after close");
    if (events.empty()) return;
    // Checked here, not only by the encoder, so that the error comes from the call that passed
    // the event even though the batch is encoded one call later.
    TimeUs prev = last_t_;
    for (std::size_t i = 0; i < events.size(); ++i) {
      const Event& e = events[i];
      if (!geometry_.contains(e.x, e.y)) {
        throw FormatError(name_, events_ + i,
                          "event (" + std::to_string(e.x) + "," + std::to_string(e.y) + ") outside the " +
                              std::to_string(geometry_.width) + "x" + std::to_string(geometry_.height) +
                              " geometry",
                          OffsetKind::kEvent);
      }
      if (e.t < prev || e.t < 0 || e.t >= kMaxRawEncodeTimeUs) {
        throw FormatError(name_, events_ + i,
                          "event time " + std::to_string(e.t) + " us is earlier than the previous event (" +
                              std::to_string(prev) + " us) or outside [0, 2^40) us",
                          OffsetKind::kEvent);
      }
      prev = e.t;
    }
    encode_staged();
    staged_.assign(events.begin(), events.end());
    events_ += events.size();
    last_t_ = prev;
  }

  void write_triggers(std::span<const TriggerEvent> triggers) override {
    if (closed_) throw Error(name_ + ": write after close");
    for (std::size_t i = 0; i < triggers.size(); ++i) {
      const TriggerEvent& tr = triggers[i];
      const std::uint64_t index = triggers_ + i;
      if (tr.id < 0 || tr.id > Encoder::kMaxTriggerId) {
        throw FormatError(name_, index,
                          "trigger channel id " + std::to_string(tr.id) + " outside 0.." +
                              std::to_string(Encoder::kMaxTriggerId),
                          OffsetKind::kTrigger);
      }
      if (tr.t < 0 || tr.t >= kMaxRawEncodeTimeUs) {
        throw FormatError(name_, index, "trigger time " + std::to_string(tr.t) + " us outside [0, 2^40) us",
                          OffsetKind::kTrigger);
      }
      if (tr.t < encoded_t_) {
        throw FormatError(name_, index,
                          "trigger at " + std::to_string(tr.t) + " us is earlier than events already encoded (" +
                              std::to_string(encoded_t_) +
                              " us); give triggers no later than the write() after their events",
                          OffsetKind::kTrigger);
      }
      // Sorted insertion, stable for equal times; usually an append.
      const auto at = std::upper_bound(pending_.begin(), pending_.end(), tr.t,
                                       [](TimeUs t, const TriggerEvent& p) { return t < p.t; });
      pending_.insert(at, tr);
    }
    triggers_ += triggers.size();
  }

  void close() override {
    if (closed_) throw Error(name_ + ": close called twice");
    encode_staged();
    for (const TriggerEvent& tr : pending_) encoder_.encode_trigger(tr);
    pending_.clear();
    encoder_.finish();
    drain();
    file_.commit();
    closed_ = true;
  }

 private:
  // Events are handed to the encoder in slices so that its word buffer stays small.
  static constexpr std::size_t kSlice = 1 << 16;

  void encode_range(const Event* first, const Event* last) {
    while (first != last) {
      const std::size_t n = std::min<std::size_t>(kSlice, static_cast<std::size_t>(last - first));
      encoder_.encode(EventSpan(first, n));
      drain();
      first += n;
    }
  }

  // Encodes the staged batch with the pending triggers that fall inside it, in time order (a
  // trigger goes after the events of its own timestamp).
  void encode_staged() {
    if (staged_.empty()) return;
    const Event* first = staged_.data();
    const Event* const last = first + staged_.size();
    const TimeUs batch_end = staged_.back().t;
    while (!pending_.empty() && pending_.front().t <= batch_end) {
      const TriggerEvent tr = pending_.front();
      const Event* split = std::upper_bound(first, last, tr.t, [](TimeUs t, const Event& e) { return t < e.t; });
      encode_range(first, split);
      encoder_.encode_trigger(tr);
      pending_.pop_front();
      first = split;
    }
    encode_range(first, last);
    encoded_t_ = batch_end;
    staged_.clear();
  }

  void drain() {
    write_words(file_, encoder_.words());
    encoder_.clear_words();
  }

  AtomicFile file_;
  std::string name_;
  Geometry geometry_;
  Encoder encoder_;
  std::vector<Event> staged_;
  std::deque<TriggerEvent> pending_;
  std::uint64_t events_ = 0;
  std::uint64_t triggers_ = 0;
  TimeUs last_t_ = std::numeric_limits<TimeUs>::min();     // last event accepted by write()
  TimeUs encoded_t_ = std::numeric_limits<TimeUs>::min();  // last event handed to the encoder
  bool closed_ = false;
};

}  // namespace

std::unique_ptr<EventReader> open_raw_reader(const std::filesystem::path& path, const ReadOptions& options) {
  const std::string name = path.string();
  FilePtr file(std::fopen(path.c_str(), "rb"));
  if (!file) throw IoError(io_message(name, "open"));

  // The header is read in growing prefixes: it ends at "% end" or at the first non-header line.
  std::vector<std::uint8_t> prefix;
  std::optional<RawHeader> header;
  std::size_t want = 4096;
  bool eof = false;
  while (!header) {
    const std::size_t old = prefix.size();
    prefix.resize(want);
    const std::size_t got = std::fread(prefix.data() + old, 1, want - old, file.get());
    if (got < want - old) {
      if (std::ferror(file.get()) != 0) throw IoError(io_message(name, "read"));
      eof = true;
    }
    prefix.resize(old + got);
    header = parse_raw_header_prefix(prefix, name, !eof);
    want = std::min(want * 4, kMaxRawHeaderBytes);
  }
  const RawStreamDescription desc = describe_raw_stream(*header, name);
  if (std::fseek(file.get(), static_cast<long>(header->data_offset), SEEK_SET) != 0) {
    throw IoError(io_message(name, "seek"));
  }

  StreamInfo info;
  info.format = desc.format;
  info.geometry = desc.geometry;
  info.header = header->entries;
  info.data_offset = header->data_offset;
  const std::size_t buffer = options.buffer_bytes;
  switch (desc.format) {
    case Format::kEvt3:
      return std::make_unique<RawReader<Evt3Decoder>>(std::move(file), name, std::move(info),
                                                      Evt3Decoder(desc.geometry, options.time_shift), buffer);
    case Format::kEvt2:
      return std::make_unique<RawReader<Evt2Decoder>>(std::move(file), name, std::move(info),
                                                      Evt2Decoder(desc.geometry, options.time_shift), buffer);
    case Format::kEvt21:
      return std::make_unique<RawReader<Evt21Decoder>>(
          std::move(file), name, std::move(info),
          Evt21Decoder(desc.evt21_endianness, desc.geometry, options.time_shift), buffer);
    default: break;
  }
  throw FormatError(name, 0, "RAW header names a format evlink does not decode");
}

std::unique_ptr<EventWriter> open_raw_writer(const std::filesystem::path& path, Format format, Geometry geometry) {
  const std::string name = path.string();
  switch (format) {
    case Format::kEvt3:
      return std::make_unique<RawWriter<Evt3Encoder>>(path, geometry, Evt3Encoder(geometry, name),
                                                      format_raw_header(format, geometry));
    case Format::kEvt2:
      return std::make_unique<RawWriter<Evt2Encoder>>(path, geometry, Evt2Encoder(geometry, name),
                                                      format_raw_header(format, geometry));
    case Format::kEvt21:
      return std::make_unique<RawWriter<Evt21Encoder>>(
          path, geometry, Evt21Encoder(Evt21Endianness::kLegacy, geometry, name), format_raw_header(format, geometry));
    default: break;
  }
  throw Error(name + ": " + format_name(format) + " is not a RAW format (expected evt3, evt2 or evt21)");
}

}  // namespace evlink::io
