#include "evlink/io/evt21.hpp"

#include <algorithm>
#include <bit>
#include <limits>

#include "raw_words.hpp"

namespace evlink::io {

namespace {

using detail::put_event;

constexpr std::uint32_t kHighMask = detail::kEvt2HighMask;
constexpr std::size_t kMaxEventsPerWord = 32;

}  // namespace

Evt21Decoder::Evt21Decoder(Evt21Endianness endianness, Geometry geometry, bool time_shift) noexcept
    : RawDecoderBase(geometry, time_shift),
      legacy_(endianness == Evt21Endianness::kLegacy),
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
    w = find_time_base(words, words_consumed, [hi_shift](Word v) {
      return (static_cast<std::uint32_t>(v >> hi_shift) >> 28) == evt21::kTimeHigh;
    });
    if (w == nullptr) return 0;
    shift_ = time_.start(static_cast<std::uint32_t>(*w++ >> hi_shift) & kHighMask, time_shift_enabled_);
  }

  const std::uint32_t x_limit = x_limit_;
  const std::uint32_t y_limit = y_limit_;
  TimeUs base = time_.base;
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
          const bool wrap = h < time_.high && time_.high - h >= kHighMask;
          stats_.time_wraps += wrap ? 1 : 0;
          time_.advance(h, wrap);
          base = time_.base;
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
  return finish_decode(words, w, out, o, dropped, backwards, words_consumed);
}

// ---------------------------------------------------------------------------------------------

Evt21Encoder::Evt21Encoder(Evt21Endianness endianness, Geometry geometry, std::string file)
    : RawEncoderBase(geometry, std::move(file), "EVT2.1"), legacy_(endianness == Evt21Endianness::kLegacy) {}

Evt21Encoder::Word Evt21Encoder::store(std::uint32_t high_half, std::uint32_t low_half) const noexcept {
  return legacy_ ? (std::uint64_t{low_half} << 32) | high_half : (std::uint64_t{high_half} << 32) | low_half;
}

Evt21Encoder::Word* Evt21Encoder::advance_time(Word* p, TimeUs t) {
  return detail::advance_evt2_time(buf_, p, t, started_, high_, [this](std::uint64_t v) {
    return store((evt21::kTimeHigh << 28) | static_cast<std::uint32_t>(v & kHighMask), 0);
  });
}

Evt21Encoder::Word* Evt21Encoder::flush_group(Word* p) {
  p = reserve(p, 1);
  *p++ = store((group_.p << 28) | static_cast<std::uint32_t>((t_ & 63) << 22) | ((group_.block << 5) << 11) | group_.y,
               group_.mask);
  group_.open = false;
  return p;
}

void Evt21Encoder::encode(EventSpan events) {
  Word* p = reserve(buf_.data() + size_, events.size() + 64);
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
      if ((e.t >> 6) != high_ || !started_) p = advance_time(p, e.t);
      t_ = e.t;
    }
    group_.start(x, y, pol);
  }
  size_ = static_cast<std::size_t>(p - buf_.data());
  events_ += events.size();
}

void Evt21Encoder::encode_trigger(const TriggerEvent& trigger) {
  Word* p = buf_.data() + size_;
  if (group_.open) p = flush_group(p);
  check_trigger(p, trigger, kMaxTriggerId);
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
  if (group_.open) size_ = static_cast<std::size_t>(flush_group(buf_.data() + size_) - buf_.data());
}

}  // namespace evlink::io
