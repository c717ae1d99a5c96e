#include "evlink/io/evt3.hpp"

#include <algorithm>
#include <bit>
#include <limits>

#include "raw_words.hpp"

namespace evlink::io {

namespace {

using detail::put_event;

// Most events one word can produce (a VECT_12).
constexpr std::size_t kMaxEventsPerWord = 12;
// A TIME_HIGH drop of at least half its 12-bit range is a wrap of the 24-bit sensor clock.
constexpr std::uint32_t kWrapThreshold = 2048;

struct Emitted {
  Event* o;
  std::uint32_t dropped;
};

// Events of a vector: bit i of mask is an event at base_x + i. The bounds test is hoisted out of
// the bit loop for the usual in-bounds case.
inline Emitted emit_vector(Event* o, std::uint32_t mask, std::uint32_t bits, std::uint32_t base_x, std::uint32_t y,
                           std::uint32_t p, TimeUs t, std::uint32_t x_limit, std::uint32_t y_limit) noexcept {
  std::uint32_t dropped = 0;
  if (y < y_limit && base_x + bits <= x_limit) {
    // IMX636 vectors mostly hold two events: the first two bits are written without a loop (a
    // missing bit writes a dummy event that is not kept), so the loop below rarely runs and its
    // exit branch rarely misses.
    if (mask != 0) {
      put_event(o++, base_x + static_cast<std::uint32_t>(std::countr_zero(mask)), y, p, t);
      mask &= mask - 1;
      put_event(o, base_x + static_cast<std::uint32_t>(std::countr_zero(mask)), y, p, t);
      o += mask != 0 ? 1 : 0;
      mask &= mask - 1;
    }
    for (; mask != 0; mask &= mask - 1) {
      put_event(o++, base_x + static_cast<std::uint32_t>(std::countr_zero(mask)), y, p, t);
    }
  } else {
    for (; mask != 0; mask &= mask - 1) {
      const std::uint32_t x = base_x + static_cast<std::uint32_t>(std::countr_zero(mask));
      const bool ok = y < y_limit && x < x_limit;
      put_event(o, x, y, p, t);
      o += ok ? 1 : 0;
      dropped += ok ? 0 : 1;
    }
  }
  return {o, dropped};
}

// The 32-bit mask of a VECT_12, VECT_12, VECT_8 triple starting at w, if there is one before end.
inline bool vector_triple(const std::uint16_t* w, const std::uint16_t* end, std::uint32_t& mask) noexcept {
  if (end - w < 3 || (w[0] >> 12) != evt3::kVect12 || (w[1] >> 12) != evt3::kVect12 || (w[2] >> 12) != evt3::kVect8) {
    return false;
  }
  mask = (w[0] & 0xFFFu) | ((w[1] & 0xFFFu) << 12) | ((w[2] & 0xFFu) << 24);
  return true;
}

struct CheckedRun {
  Event* o;
  std::uint32_t y;
  std::uint32_t dropped;
};

// Decodes a run of ADDR_Y / ADDR_X words one by one, dropping out-of-bounds events. Only used
// again on a run the fast loop found to contain such an event.
CheckedRun decode_rows_checked(const std::uint16_t* w, const std::uint16_t* end, Event* o, std::uint32_t y, TimeUs t,
                               std::uint32_t x_limit, std::uint32_t y_limit) noexcept {
  CheckedRun r{o, y, 0};
  for (; w != end; ++w) {
    if ((*w >> 12) == evt3::kAddrY) {
      r.y = *w & 0xFFFu;
    } else if (r.y < y_limit && (*w & 0x7FFu) < x_limit) {
      put_event(r.o++, *w & 0x7FFu, r.y, (*w >> 11) & 1u, t);
    } else {
      ++r.dropped;
    }
  }
  return r;
}

// t = (wraps << 24 | TIME_HIGH << 12 | TIME_LOW) - shift.
constexpr TimeUs compose_time(std::uint64_t loop, std::uint32_t high, std::uint32_t low, TimeUs shift) noexcept {
  return static_cast<TimeUs>((loop << 24) | (std::uint64_t{high} << 12) | low) - shift;
}

constexpr std::uint16_t word(unsigned type, std::uint32_t payload) noexcept {
  return static_cast<std::uint16_t>((type << 12) | (payload & 0xFFF));
}

}  // namespace

Evt3Decoder::Evt3Decoder(Geometry geometry, bool time_shift) noexcept
    : RawDecoderBase(geometry, time_shift), last_event_t_(std::numeric_limits<TimeUs>::min()) {}

std::size_t Evt3Decoder::decode(std::span<const Word> words, std::span<Event> out, std::size_t& words_consumed,
                                std::vector<TriggerEvent>* triggers) {
  const Word* w = words.data();
  const Word* const w_end = w + words.size();
  Event* o = out.data();
  Event* const o_end = o + out.size();

  if (!have_time_base_) {
    w = find_time_base(words, words_consumed, [](Word v) { return (v >> 12) == evt3::kTimeHigh; });
    if (w == nullptr) return 0;
    high_ = *w & 0xFFFu;
    shift_ = (time_shift_enabled_ && high_ > 0) ? static_cast<TimeUs>(high_ - 1) << 12 : 0;
    t_ = compose_time(loop_, high_, low_, shift_);
    ++w;
  }

  // The state lives in locals inside the loop so that the compiler keeps it in registers.
  const std::uint32_t x_limit = x_limit_;
  const std::uint32_t y_limit = y_limit_;
  const std::uint32_t bias = detail::bounds_bias(x_limit, y_limit);
  std::uint64_t loop = loop_;
  std::uint32_t high = high_;
  std::uint32_t low = low_;
  TimeUs t = t_;
  const TimeUs shift = shift_;
  std::uint32_t y = y_;
  std::uint32_t base_x = base_x_;
  std::uint32_t vector_p = vector_p_;
  bool have_base_x = have_base_x_;
  unsigned others_state = others_state_;
  std::uint64_t dropped = 0;
  std::uint64_t orphans = 0;
  std::uint64_t reserved = 0;
  std::uint64_t others = 0;
  std::uint64_t wraps = 0;
  std::uint64_t backwards = 0;
  // time_backwards counts runs of events (one time value each) that start below the last event
  // emitted; tracking runs at time words keeps the per-event path free of the comparison.
  Event* run_start = o;
  TimeUs last_event_t = last_event_t_;
  bool run_backwards = run_backwards_;

  for (;;) {
    const auto free = static_cast<std::size_t>(o_end - o);
    if (free < kMinOutputSpace || w == w_end) break;
    // Words that certainly fit in the output: no per-word space check in the inner loops.
    const std::size_t n =
        std::min(static_cast<std::size_t>(w_end - w), (free - kMinOutputSpace) / kMaxEventsPerWord + 1);
    const Word* const block_end = w + n;
    while (w != block_end) {
      // ADDR_Y and ADDR_X, most words of any CD stream, in a tight loop without a branch on which
      // of the two a word is (rows and columns alternate as the data does, so such a branch
      // would miss often): every word writes a candidate event, only ADDR_X advances. Bounds are
      // accumulated and checked once per run; a failing run (corrupt data only) is decoded again
      // by decode_rows_checked().
      const Word* const run = w;
      Event* const run_out = o;
      const std::uint32_t run_y = y;
      std::uint32_t bounds = 0;
      for (; w != block_end; ++w) {
        const std::uint32_t v = *w;
        const std::uint32_t type = v >> 12;
        if ((type & ~2u) != 0) break;
        const std::uint32_t is_x = type >> 1;
        const std::uint32_t row_word = is_x - 1;  // all ones for ADDR_Y
        // Bit 11 of ADDR_Y is the master/slave tag; keeping it makes tagged rows out of bounds.
        y ^= (y ^ v) & row_word & 0xFFFu;
        const std::uint32_t xy = (v & 0x7FFu) | (y << 16);
        bounds |= (xy + bias) & ~row_word;
        detail::put_packed(o, xy | (std::uint64_t{v & 0x800u} << 21), t);
        o += is_x;
      }
      if (w != run) {
        others_state = 0;
        if ((bounds & detail::kOutOfBoundsBits) != 0) {
          const CheckedRun c = decode_rows_checked(run, w, run_out, run_y, t, x_limit, y_limit);
          o = c.o;
          y = c.y;
          dropped += c.dropped;
        }
      }
      if (w == block_end) break;

      const std::uint32_t v = *w;
      const std::uint32_t type = v >> 12;
      // Only OTHERS and CONTINUED_12 keep a continuation open; every other word closes it.
      const unsigned continuation = others_state;
      others_state = 0;
      switch (type) {
        case evt3::kVectBaseX: {
          base_x = v & 0x7FFu;
          vector_p = (v >> 11) & 1u;
          have_base_x = true;
          // The IMX636 follows each VECT_BASE_X with a VECT_12, VECT_12, VECT_8 triple: taking
          // it here saves a trip out of the row loop. Same events as word by word.
          std::uint32_t mask = 0;
          if (vector_triple(w + 1, block_end, mask)) {
            const Emitted e = emit_vector(o, mask, 32, base_x, y, vector_p, t, x_limit, y_limit);
            o = e.o;
            dropped += e.dropped;
            base_x += 32;
            w += 3;
          }
          break;
        }
        case evt3::kVect12:
        case evt3::kVect8: {
          if (!have_base_x) {
            ++orphans;
            break;
          }
          std::uint32_t mask = v & (type == evt3::kVect12 ? 0xFFFu : 0xFFu);
          std::uint32_t bits = type == evt3::kVect12 ? 12 : 8;
          if (vector_triple(w, block_end, mask)) {
            bits = 32;
            w += 2;
          }
          const Emitted e = emit_vector(o, mask, bits, base_x, y, vector_p, t, x_limit, y_limit);
          o = e.o;
          dropped += e.dropped;
          base_x += bits;
          break;
        }
        case evt3::kTimeLow:
        case evt3::kTimeHigh: {
          const std::uint32_t value = v & 0xFFFu;
          if (type == evt3::kTimeLow) {
            if (value == low) break;
            low = value;
          } else {
            if (high >= value + kWrapThreshold) {
              ++loop;
              ++wraps;
            }
            if (value == high) break;
            high = value;
            low = 0;
          }
          if (o != run_start) {
            backwards += run_backwards ? 1 : 0;
            last_event_t = t;
          }
          run_start = o;
          t = compose_time(loop, high, low, shift);
          run_backwards = t < last_event_t;
          break;
        }
        case evt3::kExtTrigger:
          if (triggers != nullptr) {
            triggers->push_back(TriggerEvent{t, static_cast<std::int16_t>(v & 1u),
                                             static_cast<std::int16_t>((v >> 8) & 0xFu)});
          }
          break;
        case evt3::kOthers:
          ++others;
          others_state = 1;
          others_subtype_ = v & 0xFFFu;
          others_payload_ = 0;
          break;
        case evt3::kContinued12:
          if (continuation == 1 || continuation == 2) {
            others_payload_ |= (v & 0xFFFu) << (12 * (continuation - 1));
            others_state = continuation + 1;
            ++others;
          } else {
            ++reserved;
          }
          break;
        case evt3::kContinued4:
          if (continuation == 3) {
            others_payload_ |= (v & 0xFu) << 24;
            ++others;
            if (others_subtype_ == evt3::kMasterInCdEventCount) stats_.erc_in_count += others_payload_;
            if (others_subtype_ == evt3::kMasterRateControlCdEventCount) stats_.erc_out_count += others_payload_;
          } else {
            ++reserved;
          }
          break;
        default:  // 0x1 (EM row), 0x9, 0xB, 0xC, 0xD (IMU): reserved, ignored
          ++reserved;
          break;
      }
      ++w;
    }
  }
  if (o != run_start) {
    backwards += run_backwards ? 1 : 0;
    last_event_t = t;
    run_backwards = false;
  }

  loop_ = loop;
  high_ = high;
  low_ = low;
  t_ = t;
  y_ = y;
  base_x_ = base_x;
  vector_p_ = vector_p;
  have_base_x_ = have_base_x;
  others_state_ = others_state;
  last_event_t_ = last_event_t;
  run_backwards_ = run_backwards;
  stats_.orphan_vectors += orphans;
  stats_.reserved_words += reserved;
  stats_.others_words += others;
  stats_.time_wraps += wraps;
  return finish_decode(words, w, out, o, dropped, backwards, words_consumed);
}

// ---------------------------------------------------------------------------------------------

Evt3Encoder::Evt3Encoder(Geometry geometry, std::string file) : RawEncoderBase(geometry, std::move(file), "EVT3") {}

Evt3Encoder::Word* Evt3Encoder::advance_time(Word* p, TimeUs t) {
  const std::int64_t h = t >> 12;
  const auto l = static_cast<std::uint32_t>(t & 0xFFF);
  // Every TIME_HIGH step is at most half the 12-bit range, so that the decoder's wrap rule
  // recognises each wrap it crosses; a first time beyond 2^24 is reached by stepping from 0.
  p = reserve(p, static_cast<std::size_t>((h - (started_ ? high_ : 0)) / kWrapThreshold) + 4);
  if (!started_) {
    high_ = h < 4096 ? h : 0;
    *p++ = word(evt3::kTimeHigh, static_cast<std::uint32_t>(high_));
    low_ = 0;
    started_ = true;
  }
  if (h != high_) {
    while (h - high_ > static_cast<std::int64_t>(kWrapThreshold)) {
      high_ += kWrapThreshold;
      *p++ = word(evt3::kTimeHigh, static_cast<std::uint32_t>(high_ & 0xFFF));
    }
    high_ = h;
    *p++ = word(evt3::kTimeHigh, static_cast<std::uint32_t>(h & 0xFFF));
    low_ = 0;
  }
  if (l != low_) {
    *p++ = word(evt3::kTimeLow, l);
    low_ = l;
  }
  t_ = t;
  base_valid_ = false;
  return p;
}

Evt3Encoder::Word* Evt3Encoder::flush_group(Word* p) {
  p = reserve(p, 40);
  if (static_cast<std::int32_t>(group_.y) != y_) {
    *p++ = word(evt3::kAddrY, group_.y);
    y_ = static_cast<std::int32_t>(group_.y);
    base_valid_ = false;
  }
  const std::uint32_t x0 = group_.block << 5;
  const bool base_ready = base_valid_ && base_x_ == x0 && vector_p_ == group_.p;
  if (group_.count > (base_ready ? 3u : 4u) && x0 + 32 <= geometry_.width) {
    if (!base_ready) *p++ = word(evt3::kVectBaseX, x0 | (group_.p << 11));
    *p++ = word(evt3::kVect12, group_.mask & 0xFFF);
    *p++ = word(evt3::kVect12, (group_.mask >> 12) & 0xFFF);
    *p++ = word(evt3::kVect8, (group_.mask >> 24) & 0xFF);
    base_valid_ = true;
    base_x_ = x0 + 32;
    vector_p_ = group_.p;
  } else {
    for (std::uint32_t m = group_.mask; m != 0; m &= m - 1) {
      *p++ = word(evt3::kAddrX, (x0 + static_cast<std::uint32_t>(std::countr_zero(m))) | (group_.p << 11));
    }
    base_valid_ = false;
  }
  group_.open = false;
  return p;
}

void Evt3Encoder::encode(EventSpan events) {
  Word* p = reserve(buf_.data() + size_, 2 * events.size() + 64);
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    const std::uint32_t x = e.x;
    const std::uint32_t y = e.y;
    const std::uint32_t pol = e.p != 0 ? 1u : 0u;
    check_position(p, events_ + i, x, y);
    if (group_.open) {
      if (e.t == t_ && group_.extend(x, y, pol)) continue;
      p = flush_group(p);
    }
    if (e.t != t_ || !started_) {
      check_event_time(p, events_ + i, e.t);
      p = advance_time(p, e.t);
    }
    group_.start(x, y, pol);
  }
  size_ = static_cast<std::size_t>(p - buf_.data());
  events_ += events.size();
}

void Evt3Encoder::encode_trigger(const TriggerEvent& trigger) {
  Word* p = buf_.data() + size_;
  if (group_.open) p = flush_group(p);
  check_trigger(p, trigger, kMaxTriggerId);
  if (trigger.t != t_ || !started_) p = advance_time(p, trigger.t);
  p = reserve(p, 1);
  *p++ = word(evt3::kExtTrigger, (static_cast<std::uint32_t>(trigger.id) << 8) | (trigger.p != 0 ? 1u : 0u));
  base_valid_ = false;
  size_ = static_cast<std::size_t>(p - buf_.data());
  ++triggers_;
}

void Evt3Encoder::finish() {
  if (group_.open) size_ = static_cast<std::size_t>(flush_group(buf_.data() + size_) - buf_.data());
}

}  // namespace evlink::io
