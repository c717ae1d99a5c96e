#include "evlink/io/evt21.hpp"

#include <algorithm>
#include <bit>
#include <limits>

#include "evlink/core/error.hpp"
#include "raw_words.hpp"

namespace evlink::io {

namespace {

using detail::put_event;

constexpr std::uint32_t kHighMask = 0x0FFFFFFF;   // TIME_HIGH payload, t bits 33..6
constexpr std::size_t kMaxEventsPerWord = 32;

}  // namespace

Evt21Decoder::Evt21Decoder(Evt21Endianness endianness, Geometry geometry, bool time_shift) noexcept
    : legacy_(endianness == Evt21Endianness::kLegacy),
      x_limit_(detail::coordinate_limit(geometry.width)),
      y_limit_(detail::coordinate_limit(geometry.height)),
      time_shift_enabled_(time_shift),
      last_t_(std::numeric_limits<TimeUs>::min()) {}

std::size_t Evt21Decoder::decode(std::span<const Word> words, std::span<Event> out, std::size_t& words_consumed,
                                 std::vector<TriggerEvent>* triggers) {
  // The half with type, time and address sits in the low 32 bits in legacy order, in the high
  // 32 bits in little-endian order; a shift chosen once replaces a per-word branch.
  const unsigned hi_shift = legacy_ ? 0 : 32;
  const unsigned mask_shift = 32 - hi_shift;
  const Word* w = words.data();
  const Word* const w_end = w + words.size();
  Event* o = out.data();
  Event* const o_end = o + out.size();

  if (!have_time_base_) {
    while (w != w_end && (static_cast<std::uint32_t>(*w >> hi_shift) >> 28) != evt21::kTimeHigh) ++w;
    stats_.words_before_time_base += static_cast<std::uint64_t>(w - words.data());
    if (w == w_end) {
      words_consumed = words.size();
      stats_.words += words.size();
      return 0;
    }
    have_time_base_ = true;
    high_ = static_cast<std::uint32_t>(*w >> hi_shift) & kHighMask;
    shift_ = time_shift_enabled_ ? static_cast<TimeUs>(high_) << 6 : 0;
    base_ = (static_cast<TimeUs>(high_) << 6) - shift_;
    ++w;
  }

  const std::uint32_t x_limit = x_limit_;
  const std::uint32_t y_limit = y_limit_;
  TimeUs base = base_;
  TimeUs last_t = last_t_;
  std::uint64_t dropped = 0;
  std::uint64_t backwards = 0;

  for (;;) {
    const auto free = static_cast<std::size_t>(o_end - o);
    if (free < kMinOutputSpace || w == w_end) break;
    const std::size_t n =
        std::min(static_cast<std::size_t>(w_end - w), (free - kMinOutputSpace) / kMaxEventsPerWord + 1);
    const Word* const block_end = w + n;
    for (; w != block_end; ++w) {
      const auto hi = static_cast<std::uint32_t>(*w >> hi_shift);
      const auto low = static_cast<std::uint32_t>(*w >> mask_shift);
      const std::uint32_t type = hi >> 28;
      if (type <= evt21::kCdOn) {
        const std::uint32_t x0 = (hi >> 11) & 0x7FFu;
        const std::uint32_t y = hi & 0x7FFu;
        const TimeUs t = base + ((hi >> 22) & 63u);
        std::uint32_t mask = low;
        if (mask != 0) {
          backwards += t < last_t ? 1 : 0;
          last_t = t;
        }
        if (y < y_limit && x0 + 32 <= x_limit) {
          while (mask != 0) {
            put_event(o++, x0 + static_cast<std::uint32_t>(std::countr_zero(mask)), y, type, t);
            mask &= mask - 1;
          }
        } else {
          while (mask != 0) {
            const std::uint32_t x = x0 + static_cast<std::uint32_t>(std::countr_zero(mask));
            const bool ok = y < y_limit && x < x_limit;
            put_event(o, x, y, type, t);
            o += ok ? 1 : 0;
            dropped += ok ? 0 : 1;
            mask &= mask - 1;
          }
        }
        continue;
      }
      switch (type) {
        case evt21::kTimeHigh: {
          const std::uint32_t h = hi & kHighMask;
          // OpenEB's EVT 2.1 rule: only a drop of the whole range is a wrap.
          if (h < high_ && high_ - h >= kHighMask) {
            base_ += TimeUs{1} << 34;
            ++stats_.time_wraps;
          }
          base_ += (static_cast<TimeUs>(h) - static_cast<TimeUs>(high_)) << 6;
          high_ = h;
          base = base_;
          break;
        }
        case evt21::kExtTrigger:
          if (triggers != nullptr) {
            triggers->push_back(TriggerEvent{base + ((hi >> 22) & 63u), static_cast<std::int16_t>(hi & 1u),
                                             static_cast<std::int16_t>((hi >> 8) & 0x1Fu)});
          }
          break;
        case evt21::kOthers: {
          ++stats_.others_words;
          const std::uint32_t subtype = hi & 0xFFFFu;
          if (subtype == evt21::kMasterInCdEventCount) stats_.erc_in_count += low & 0x3FFFFFu;
          if (subtype == evt21::kMasterRateControlCdEventCount) stats_.erc_out_count += low & 0x3FFFFFu;
          break;
        }
        case evt21::kContinued:
          ++stats_.others_words;
          break;
        default:
          ++stats_.reserved_words;
          break;
      }
    }
  }

  last_t_ = last_t;
  stats_.out_of_bounds += dropped;
  stats_.time_backwards += backwards;
  words_consumed = static_cast<std::size_t>(w - words.data());
  stats_.words += words_consumed;
  return static_cast<std::size_t>(o - out.data());
}

// ---------------------------------------------------------------------------------------------

Evt21Encoder::Evt21Encoder(Evt21Endianness endianness, Geometry geometry, std::string file)
    : legacy_(endianness == Evt21Endianness::kLegacy), geometry_(geometry), file_(std::move(file)) {
  if (!geometry.known() || geometry.width > detail::kCoordinateLimit || geometry.height > detail::kCoordinateLimit) {
    throw Error("EVT2.1 encoder: geometry " + std::to_string(geometry.width) + "x" +
                std::to_string(geometry.height) + " must be known and at most 2048x2048");
  }
}

Evt21Encoder::Word Evt21Encoder::store(std::uint32_t high_half, std::uint32_t low_half) const noexcept {
  return legacy_ ? (std::uint64_t{low_half} << 32) | high_half : (std::uint64_t{high_half} << 32) | low_half;
}

Evt21Encoder::Word* Evt21Encoder::reserve(Word* p, std::size_t n) { return detail::reserve_words(buf_, p, n); }

void Evt21Encoder::fail(Word* p, std::uint64_t index, const std::string& what) {
  size_ = static_cast<std::size_t>(p - buf_.data());
  throw FormatError(file_, index, what, OffsetKind::kEvent);
}

Evt21Encoder::Word* Evt21Encoder::advance_time(Word* p, TimeUs t) {
  const std::int64_t h = t >> 6;
  const auto time_high = [this](std::uint64_t v) {
    return store((evt21::kTimeHigh << 28) | static_cast<std::uint32_t>(v & kHighMask), 0);
  };
  // Wraps as TIME_HIGH(max), TIME_HIGH(0), the one drop the EVT 2.1 decoder takes for a wrap.
  p = reserve(p, static_cast<std::size_t>(2 * ((h >> 28) - (started_ ? high_ >> 28 : 0)) + 4));
  if (!started_) {
    high_ = h <= kHighMask ? h : 0;
    *p++ = time_high(static_cast<std::uint64_t>(high_));
    started_ = true;
  }
  while ((h >> 28) > (high_ >> 28)) {
    if ((high_ & kHighMask) != kHighMask) *p++ = time_high(kHighMask);
    high_ = ((high_ >> 28) + 1) << 28;
    *p++ = time_high(0);
  }
  if (h != high_) {
    high_ = h;
    *p++ = time_high(static_cast<std::uint64_t>(h));
  }
  return p;
}

Evt21Encoder::Word* Evt21Encoder::flush_group(Word* p) {
  p = reserve(p, 1);
  *p++ = store((group_p_ << 28) | static_cast<std::uint32_t>((t_ & 63) << 22) | ((group_block_ << 5) << 11) | group_y_,
               group_mask_);
  group_open_ = false;
  return p;
}

void Evt21Encoder::encode(EventSpan events) {
  Word* p = reserve(buf_.data() + size_, events.size() + 64);
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    const std::uint32_t x = e.x;
    const std::uint32_t y = e.y;
    const std::uint32_t pol = e.p != 0 ? 1u : 0u;
    if (x >= geometry_.width || y >= geometry_.height) {
      fail(p, events_ + i,
           "event (" + std::to_string(x) + "," + std::to_string(y) + ") outside the " +
               std::to_string(geometry_.width) + "x" + std::to_string(geometry_.height) + " geometry");
    }
    if (group_open_) {
      const std::uint32_t bit = x & 31;
      if (e.t == t_ && y == group_y_ && pol == group_p_ && (x >> 5) == group_block_ && bit > group_last_bit_) {
        group_mask_ |= 1u << bit;
        group_last_bit_ = bit;
        continue;
      }
      p = flush_group(p);
    }
    if (e.t != t_ || !started_) {
      if (started_ && e.t < t_) {
        fail(p, events_ + i,
             "event time " + std::to_string(e.t) + " us is earlier than the previous " + std::to_string(t_) + " us");
      }
      if (e.t < 0 || e.t >= kMaxRawEncodeTimeUs) {
        fail(p, events_ + i, "event time " + std::to_string(e.t) + " us outside [0, 2^40) us");
      }
      if ((e.t >> 6) != high_ || !started_) p = advance_time(p, e.t);
      t_ = e.t;
    }
    group_open_ = true;
    group_y_ = y;
    group_p_ = pol;
    group_block_ = x >> 5;
    group_mask_ = 1u << (x & 31);
    group_last_bit_ = x & 31;
  }
  size_ = static_cast<std::size_t>(p - buf_.data());
  events_ += events.size();
}

void Evt21Encoder::encode_trigger(const TriggerEvent& trigger) {
  Word* p = buf_.data() + size_;
  if (group_open_) p = flush_group(p);
  if (trigger.id < 0 || trigger.id > kMaxTriggerId) {
    fail(p, triggers_,
         "trigger channel id " + std::to_string(trigger.id) + " outside 0.." + std::to_string(kMaxTriggerId));
  }
  if ((started_ && trigger.t < t_) || trigger.t < 0 || trigger.t >= kMaxRawEncodeTimeUs) {
    fail(p, triggers_, "trigger time " + std::to_string(trigger.t) + " us is out of order or outside [0, 2^40) us");
  }
  if ((trigger.t >> 6) != high_ || !started_) p = advance_time(p, trigger.t);
  t_ = trigger.t;
  p = reserve(p, 1);
  *p++ = store((evt21::kExtTrigger << 28) | static_cast<std::uint32_t>((trigger.t & 63) << 22) |
                   (static_cast<std::uint32_t>(trigger.id) << 8) | (trigger.p != 0 ? 1u : 0u),
               0);
  size_ = static_cast<std::size_t>(p - buf_.data());
  ++triggers_;
}

void Evt21Encoder::finish() {
  if (group_open_) size_ = static_cast<std::size_t>(flush_group(buf_.data() + size_) - buf_.data());
}

}  // namespace evlink::io
