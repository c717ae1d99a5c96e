#include "evlink/io/ecf.hpp"

#include <algorithm>
#include <limits>

#include "evlink/core/error.hpp"

namespace evlink::io {

namespace {

constexpr std::uint32_t kBitYsXsPsPacked = 0x2;
constexpr std::uint32_t kBitXsPsPacked = 0x1;
constexpr std::size_t kHeaderBytes = 4 + 8;  // u32 header + u64 time origin

// Bounds-checked little-endian reader over one buffer; every failure names the absolute offset.
class Cursor {
 public:
  Cursor(std::span<const std::uint8_t> data, const std::string& file, std::uint64_t base)
      : data_(data), file_(file), base_(base) {}

  [[noreturn]] void fail(const std::string& what) const { throw FormatError(file_, base_ + pos_, "ECF: " + what); }

  void need(std::size_t n) const {
    if (data_.size() - pos_ < n) fail("buffer truncated (needs " + std::to_string(n) + " more bytes)");
  }
  std::uint8_t u8() {
    need(1);
    return data_[pos_++];
  }
  std::uint16_t u16() {
    need(2);
    const auto v = static_cast<std::uint16_t>(data_[pos_] | (data_[pos_ + 1] << 8));
    pos_ += 2;
    return v;
  }
  std::uint32_t u32() {
    need(4);
    std::uint32_t v = 0;
    for (int i = 3; i >= 0; --i) v = (v << 8) | data_[pos_ + static_cast<std::size_t>(i)];
    pos_ += 4;
    return v;
  }
  std::uint64_t u64() {
    need(8);
    std::uint64_t v = 0;
    for (int i = 7; i >= 0; --i) v = (v << 8) | data_[pos_ + static_cast<std::size_t>(i)];
    pos_ += 8;
    return v;
  }
  [[nodiscard]] std::size_t remaining() const noexcept { return data_.size() - pos_; }

 private:
  std::span<const std::uint8_t> data_;
  const std::string& file_;
  std::uint64_t base_;
  std::size_t pos_ = 0;
};

EcfHeader parse_header(std::uint32_t word, Cursor& cur) {
  EcfHeader h;
  h.events = word >> 2;
  if (h.events > kEcfMaxEvents) {
    cur.fail("event count " + std::to_string(h.events) + " exceeds " + std::to_string(kEcfMaxEvents));
  }
  // The reference decoder tests bit 1 before bit 0, so a header with both set is packed (y, x, p).
  if ((word & kBitYsXsPsPacked) != 0) {
    h.mode = EcfMode::kYsXsPsPacked;
  } else if ((word & kBitXsPsPacked) != 0) {
    h.mode = EcfMode::kXsPsPacked;
  } else {
    h.mode = EcfMode::kMaskedXs;
  }
  return h;
}

// A run of `count` values starting at event `i` must stay within the buffer's events.
void check_run(Cursor& cur, std::size_t i, std::size_t count, std::size_t n, const char* what) {
  if (count > n - i) {
    cur.fail(std::string(what) + " runs cover more than the " + std::to_string(n) + " events of the header");
  }
}

void decode_times(Cursor& cur, Event* ev, std::size_t n) {
  constexpr std::uint64_t kMaxTime = static_cast<std::uint64_t>(std::numeric_limits<TimeUs>::max());
  std::uint64_t t = cur.u64();
  if (t > kMaxTime) cur.fail("time origin " + std::to_string(t) + " does not fit a signed 64-bit time");
  std::size_t i = 0;
  while (i < n) {
    std::uint8_t v = cur.u8();
    if ((v >> 4) == 0xF) {
      // A large delta: its nibbles, least significant first, each in a 0xF? byte.
      std::uint64_t dt = 0;
      unsigned shift = 0;
      do {
        if (shift >= 64) cur.fail("time delta longer than 64 bits");
        dt |= static_cast<std::uint64_t>(v & 0xF) << shift;
        shift += 4;
        v = cur.u8();
      } while ((v >> 4) == 0xF);
      if (dt > kMaxTime - t) cur.fail("time overflows a signed 64-bit time");
      t += dt;
    }
    const unsigned small_dt = v >> 4;
    if (small_dt > kMaxTime - t) cur.fail("time overflows a signed 64-bit time");
    t += small_dt;
    std::size_t count = v & 0xF;
    if (count == 0xF) count = cur.u16();
    check_run(cur, i, count, n, "timestamp");
    const auto tv = static_cast<TimeUs>(t);
    for (std::size_t k = 0; k < count; ++k) ev[i + k].t = tv;
    i += count;
  }
}

void decode_ys(Cursor& cur, Event* ev, std::size_t n) {
  std::size_t i = 0;
  while (i < n) {
    const std::uint16_t v = cur.u16();
    const auto y = static_cast<std::uint16_t>(v >> 5);
    std::size_t count = v & 31;
    if (count == 31) count = cur.u16();
    check_run(cur, i, count, n, "y");
    for (std::size_t k = 0; k < count; ++k) ev[i + k].y = y;
    i += count;
  }
}

void decode_ps(Cursor& cur, Event* ev, std::size_t n) {
  std::size_t i = 0;
  while (i < n) {
    const std::uint8_t v = cur.u8();
    const auto p = static_cast<std::int16_t>(v >> 7);
    std::size_t count = v & 127;
    if (count == 127) count = cur.u16();
    check_run(cur, i, count, n, "polarity");
    for (std::size_t k = 0; k < count; ++k) ev[i + k].p = p;
    i += count;
  }
}

void decode_masked_xs(Cursor& cur, Event* ev, std::size_t n) {
  std::size_t i = 0;
  while (i < n) {
    const std::uint16_t v = cur.u16();
    const unsigned x = v >> 5;
    const unsigned mask = v & 31;
    ev[i++].x = static_cast<std::uint16_t>(x);
    for (unsigned j = 0; j < 5; ++j) {
      if ((mask & (1u << (4 - j))) == 0) continue;
      if (i == n) cur.fail("x mask covers more than the " + std::to_string(n) + " events of the header");
      // No encoder can mask a pixel beyond the 11-bit x range; such a word is corrupt.
      if (x + j + 1 > kEcfMaxCoordinate) cur.fail("x mask reaches x=" + std::to_string(x + j + 1) + " (above 2047)");
      ev[i++].x = static_cast<std::uint16_t>(x + j + 1);
    }
  }
}

void decode_xs_ps_packed(Cursor& cur, Event* ev, std::size_t n) {
  const std::size_t groups = (n + 3) / 4;
  cur.need(groups * 6);
  for (std::size_t g = 0; g < groups; ++g) {
    const std::uint32_t a = cur.u16();
    const std::uint32_t b = cur.u16();
    const std::uint32_t c = cur.u16();
    const std::uint32_t v[4] = {a >> 4, (a & 0xF) | ((b >> 8) << 4), (b & 0xFF) | ((c >> 12) << 8), c & 0xFFF};
    const std::size_t m = std::min<std::size_t>(4, n - 4 * g);
    for (std::size_t k = 0; k < m; ++k) {
      Event& e = ev[4 * g + k];
      e.x = static_cast<std::uint16_t>(v[k] >> 1);
      e.p = static_cast<std::int16_t>(v[k] & 1);
    }
  }
}

void decode_ys_xs_ps_packed(Cursor& cur, Event* ev, std::size_t n) {
  const std::size_t groups = (n + 3) / 4;
  cur.need(groups * 12);
  for (std::size_t g = 0; g < groups; ++g) {
    const std::uint32_t a = cur.u32();
    const std::uint32_t b = cur.u32();
    const std::uint32_t c = cur.u32();
    const std::uint32_t v[4] = {a >> 8, (a & 0xFF) | ((b >> 16) << 8), (b & 0xFFFF) | ((c >> 24) << 16),
                                c & 0xFFFFFF};
    const std::size_t m = std::min<std::size_t>(4, n - 4 * g);
    for (std::size_t k = 0; k < m; ++k) {
      Event& e = ev[4 * g + k];
      e.y = static_cast<std::uint16_t>((v[k] >> 12) & 0x7FF);
      e.x = static_cast<std::uint16_t>((v[k] >> 1) & 0x7FF);
      e.p = static_cast<std::int16_t>(v[k] & 1);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Encoder

void put_u16(std::vector<std::uint8_t>& b, std::uint32_t v) {
  b.push_back(static_cast<std::uint8_t>(v & 0xFF));
  b.push_back(static_cast<std::uint8_t>((v >> 8) & 0xFF));
}
void put_u32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF));
}
void put_u64(std::vector<std::uint8_t>& b, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF));
}

void encode_times(std::vector<std::uint8_t>& b, EventSpan ev) {
  const std::uint64_t t0 = ev.empty() ? 0 : static_cast<std::uint64_t>(ev[0].t);
  put_u64(b, t0);
  std::uint64_t cur = t0;
  std::size_t i = 0;
  while (i < ev.size()) {
    const auto t = static_cast<std::uint64_t>(ev[i].t);
    std::size_t j = i + 1;
    while (j < ev.size() && static_cast<std::uint64_t>(ev[j].t) == t) ++j;
    std::uint64_t dt = t - cur;
    unsigned small = 0;
    if (dt < 15) {
      small = static_cast<unsigned>(dt);
    } else {
      while (dt != 0) {
        b.push_back(static_cast<std::uint8_t>(0xF0 | (dt & 0xF)));
        dt >>= 4;
      }
    }
    const std::size_t count = j - i;
    if (count < 15) {
      b.push_back(static_cast<std::uint8_t>((small << 4) | count));
    } else {
      b.push_back(static_cast<std::uint8_t>((small << 4) | 0xF));
      put_u16(b, static_cast<std::uint32_t>(count));
    }
    cur = t;
    i = j;
  }
}

void encode_ys(std::vector<std::uint8_t>& b, EventSpan ev) {
  std::size_t i = 0;
  while (i < ev.size()) {
    std::size_t j = i + 1;
    while (j < ev.size() && ev[j].y == ev[i].y) ++j;
    const std::size_t count = j - i;
    const auto y = static_cast<std::uint32_t>(ev[i].y) << 5;
    if (count < 31) {
      put_u16(b, y | static_cast<std::uint32_t>(count));
    } else {
      put_u16(b, y | 31);
      put_u16(b, static_cast<std::uint32_t>(count));
    }
    i = j;
  }
}

void encode_ps(std::vector<std::uint8_t>& b, EventSpan ev) {
  std::size_t i = 0;
  while (i < ev.size()) {
    std::size_t j = i + 1;
    while (j < ev.size() && ev[j].p == ev[i].p) ++j;
    const std::size_t count = j - i;
    const unsigned p = ev[i].p != 0 ? 0x80u : 0u;
    if (count < 127) {
      b.push_back(static_cast<std::uint8_t>(p | count));
    } else {
      b.push_back(static_cast<std::uint8_t>(p | 127));
      put_u16(b, static_cast<std::uint32_t>(count));
    }
    i = j;
  }
}

void encode_masked_xs(std::vector<std::uint8_t>& b, EventSpan ev) {
  std::size_t i = 0;
  while (i < ev.size()) {
    const unsigned x0 = ev[i].x;
    unsigned mask = 0;
    unsigned last = 0;  // offset of the last pixel taken into this word (decoder emits them ascending)
    std::size_t j = i + 1;
    while (j < ev.size()) {
      const unsigned xj = ev[j].x;
      if (xj <= x0 + last || xj > x0 + 5) break;
      last = xj - x0;
      mask |= 1u << (5 - last);
      ++j;
    }
    put_u16(b, (x0 << 5) | mask);
    i = j;
  }
}

void encode_xs_ps_packed(std::vector<std::uint8_t>& b, EventSpan ev) {
  for (std::size_t g = 0; g < ev.size(); g += 4) {
    std::uint32_t v[4] = {0, 0, 0, 0};
    for (std::size_t k = 0; k < 4 && g + k < ev.size(); ++k) {
      v[k] = (static_cast<std::uint32_t>(ev[g + k].x) << 1) | static_cast<std::uint32_t>(ev[g + k].p & 1);
    }
    put_u16(b, (v[0] << 4) | (v[1] & 0xF));
    put_u16(b, ((v[1] >> 4) << 8) | (v[2] & 0xFF));
    put_u16(b, ((v[2] >> 8) << 12) | v[3]);
  }
}

void encode_ys_xs_ps_packed(std::vector<std::uint8_t>& b, EventSpan ev) {
  for (std::size_t g = 0; g < ev.size(); g += 4) {
    std::uint32_t v[4] = {0, 0, 0, 0};
    for (std::size_t k = 0; k < 4 && g + k < ev.size(); ++k) {
      const Event& e = ev[g + k];
      v[k] = (static_cast<std::uint32_t>(e.y) << 12) | (static_cast<std::uint32_t>(e.x) << 1) |
             static_cast<std::uint32_t>(e.p & 1);
    }
    put_u32(b, (v[0] << 8) | (v[1] & 0xFF));
    put_u32(b, ((v[1] >> 8) << 16) | (v[2] & 0xFFFF));
    put_u32(b, ((v[2] >> 16) << 24) | v[3]);
  }
}

void check_encodable(EventSpan events) {
  if (events.size() > kEcfMaxEvents) {
    throw Error("ECF: " + std::to_string(events.size()) + " events exceed one buffer's " +
                std::to_string(kEcfMaxEvents));
  }
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    const std::string where = "ECF: event " + std::to_string(i) + ": ";
    if (e.x > kEcfMaxCoordinate || e.y > kEcfMaxCoordinate) {
      throw Error(where + "x=" + std::to_string(e.x) + " y=" + std::to_string(e.y) + " exceed 11 bits");
    }
    if (e.p != 0 && e.p != 1) throw Error(where + "polarity " + std::to_string(e.p) + " is not 0 or 1");
    if (e.t < 0) throw Error(where + "negative time " + std::to_string(e.t) + " us");
    if (i > 0 && e.t < events[i - 1].t) {
      throw Error(where + "time " + std::to_string(e.t) + " us is before the previous " +
                  std::to_string(events[i - 1].t) + " us (ECF cannot store decreasing times)");
    }
  }
}

}  // namespace

EcfHeader ecf_read_header(std::span<const std::uint8_t> buffer, const std::string& file, std::uint64_t offset) {
  Cursor cur(buffer, file, offset);
  cur.need(kHeaderBytes);
  return parse_header(cur.u32(), cur);
}

void ecf_decode(std::span<const std::uint8_t> buffer, std::vector<Event>& out, const std::string& file,
                std::uint64_t offset) {
  Cursor cur(buffer, file, offset);
  cur.need(kHeaderBytes);
  const EcfHeader h = parse_header(cur.u32(), cur);
  const std::size_t n = h.events;
  const std::size_t old_size = out.size();
  out.resize(old_size + n);
  try {
    Event* ev = out.data() + old_size;
    for (std::size_t i = 0; i < n; ++i) ev[i].reserved = 0;
    decode_times(cur, ev, n);
    switch (h.mode) {
      case EcfMode::kYsXsPsPacked: decode_ys_xs_ps_packed(cur, ev, n); break;
      case EcfMode::kXsPsPacked:
        decode_ys(cur, ev, n);
        decode_xs_ps_packed(cur, ev, n);
        break;
      case EcfMode::kMaskedXs:
      case EcfMode::kAuto:
        decode_ys(cur, ev, n);
        decode_masked_xs(cur, ev, n);
        decode_ps(cur, ev, n);
        break;
    }
    // The encoder writes exactly the sections above; anything more means the header or a run
    // length is corrupt (or two buffers were concatenated).
    if (cur.remaining() != 0) cur.fail(std::to_string(cur.remaining()) + " bytes after the last section");
  } catch (...) {
    out.resize(old_size);
    throw;
  }
}

EcfMode ecf_choose_mode(EventSpan events) noexcept {
  // Compare each sampled event with its predecessor (1 in 4 events, as the reference encoder's
  // 0.25 sampling ratio).
  std::size_t samples = 0;
  std::size_t same_row = 0;
  std::size_t near_right = 0;
  for (std::size_t i = 1; i < events.size(); i += 4) {
    ++samples;
    if (events[i].y != events[i - 1].y) continue;
    ++same_row;
    if (events[i].x > events[i - 1].x && events[i].x <= events[i - 1].x + 5) ++near_right;
  }
  if (samples == 0 || same_row * 5 <= samples) return EcfMode::kYsXsPsPacked;  // <= 20 % share a row
  if (near_right * 25 <= samples * 2) return EcfMode::kXsPsPacked;             // <= 8 % maskable
  return EcfMode::kMaskedXs;
}

std::vector<std::uint8_t> ecf_encode(EventSpan events, EcfMode mode) {
  check_encodable(events);
  if (mode == EcfMode::kAuto) mode = ecf_choose_mode(events);
  std::uint32_t bits = 0;
  if (mode == EcfMode::kYsXsPsPacked) bits = kBitYsXsPsPacked;
  if (mode == EcfMode::kXsPsPacked) bits = kBitXsPsPacked;

  std::vector<std::uint8_t> b;
  b.reserve(kHeaderBytes + events.size() * 4);
  put_u32(b, (static_cast<std::uint32_t>(events.size()) << 2) | bits);
  encode_times(b, events);
  switch (mode) {
    case EcfMode::kYsXsPsPacked: encode_ys_xs_ps_packed(b, events); break;
    case EcfMode::kXsPsPacked:
      encode_ys(b, events);
      encode_xs_ps_packed(b, events);
      break;
    case EcfMode::kMaskedXs:
    case EcfMode::kAuto:
      encode_ys(b, events);
      encode_masked_xs(b, events);
      encode_ps(b, events);
      break;
  }
  return b;
}

}  // namespace evlink::io
