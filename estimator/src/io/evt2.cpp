#include "evlink/io/evt2.hpp"

#include <algorithm>
#include <limits>

#include "raw_words.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace evlink::io {

namespace {

using detail::put_event;

constexpr std::uint32_t kHighMask = detail::kEvt2HighMask;
// OpenEB: a TIME_HIGH drop of at least MaxTimestamp - 10 ms is a wrap of the 34-bit clock.
constexpr std::uint64_t kWrapDropUs = (std::uint64_t{kHighMask} << 6) - 10000;

// Largest word of CD type (CD_OFF 0x0, CD_ON 0x1).
constexpr std::uint32_t kLastCdWord = 0x1FFFFFFF;

struct CheckedRun {
  Event* o;
  TimeUs last_t;
  std::uint64_t dropped;
  std::uint64_t backwards;
};

// Decodes a run of CD words one by one, dropping out-of-bounds events and counting time going
// backwards. Only used again on a run the fast loop found to contain such an event.
CheckedRun decode_checked(const std::uint32_t* w, const std::uint32_t* end, Event* o, TimeUs base, TimeUs last_t,
                          std::uint32_t x_limit, std::uint32_t y_limit) noexcept {
  CheckedRun r{o, last_t, 0, 0};
  for (; w != end; ++w) {
    const std::uint32_t x = (*w >> 11) & 0x7FFu;
    const std::uint32_t y = *w & 0x7FFu;
    const TimeUs t = base + ((*w >> 22) & 63u);
    if (x < x_limit && y < y_limit) {
      put_event(r.o++, x, y, *w >> 28, t);
    } else {
      ++r.dropped;
    }
    r.backwards += t < r.last_t ? 1 : 0;
    r.last_t = t;
  }
  return r;
}

#if defined(__SSE2__)
// SSE2 (every x86-64) form of the fast CD loop in decode(): four words per step while all four
// are CD words. Accumulates the same bounds and time-order tests; returns the first word not
// handled. Other targets use the scalar loop alone.
struct VectorRun {
  const std::uint32_t* w;
  Event* o;
  std::uint32_t bounds;
  std::int32_t order;
  std::int32_t prev;
};

VectorRun decode_cd_sse2(const std::uint32_t* w, const std::uint32_t* end, Event* o, TimeUs base, std::uint32_t bias,
                         std::int32_t prev) noexcept {
  const __m128i zero = _mm_setzero_si128();
  const __m128i m11 = _mm_set1_epi32(0x7FF);
  const __m128i m6 = _mm_set1_epi32(63);
  const __m128i vbias = _mm_set1_epi32(static_cast<int>(bias));
  const __m128i vbase = _mm_set1_epi64x(base);
  __m128i bounds = zero;
  __m128i order = zero;
  for (; end - w >= 4; w += 4, o += 4) {
    const __m128i v = _mm_loadu_si128(static_cast<const __m128i*>(static_cast<const void*>(w)));
    if (_mm_movemask_epi8(_mm_cmpeq_epi32(_mm_srli_epi32(v, 29), zero)) != 0xFFFF) break;
    const __m128i xy =
        _mm_or_si128(_mm_and_si128(_mm_srli_epi32(v, 11), m11), _mm_slli_epi32(_mm_and_si128(v, m11), 16));
    const __m128i ts = _mm_and_si128(_mm_srli_epi32(v, 22), m6);
    bounds = _mm_or_si128(bounds, _mm_add_epi32(xy, vbias));
    // Each stamp minus the one before it (lane 0: minus the previous step's last stamp).
    order = _mm_or_si128(order, _mm_sub_epi32(ts, _mm_or_si128(_mm_slli_si128(ts, 4), _mm_cvtsi32_si128(prev))));
    prev = _mm_cvtsi128_si32(_mm_srli_si128(ts, 12));
    const __m128i p = _mm_srli_epi32(v, 28);
    const __m128i head01 = _mm_unpacklo_epi32(xy, p);
    const __m128i head23 = _mm_unpackhi_epi32(xy, p);
    const __m128i t01 = _mm_add_epi64(_mm_unpacklo_epi32(ts, zero), vbase);
    const __m128i t23 = _mm_add_epi64(_mm_unpackhi_epi32(ts, zero), vbase);
    auto* out = static_cast<__m128i*>(static_cast<void*>(o));
    _mm_storeu_si128(out, _mm_unpacklo_epi64(head01, t01));
    _mm_storeu_si128(out + 1, _mm_unpackhi_epi64(head01, t01));
    _mm_storeu_si128(out + 2, _mm_unpacklo_epi64(head23, t23));
    _mm_storeu_si128(out + 3, _mm_unpackhi_epi64(head23, t23));
  }
  // OR of the four lanes; a negative order lane keeps its sign bit.
  bounds = _mm_or_si128(bounds, _mm_srli_si128(bounds, 8));
  bounds = _mm_or_si128(bounds, _mm_srli_si128(bounds, 4));
  order = _mm_or_si128(order, _mm_srli_si128(order, 8));
  order = _mm_or_si128(order, _mm_srli_si128(order, 4));
  return {w, o, static_cast<std::uint32_t>(_mm_cvtsi128_si32(bounds)), _mm_cvtsi128_si32(order), prev};
}
#endif

constexpr std::uint32_t time_high_word(std::uint64_t high) noexcept {
  return (evt2::kTimeHigh << 28) | static_cast<std::uint32_t>(high & kHighMask);
}

}  // namespace

Evt2Decoder::Evt2Decoder(Geometry geometry, bool time_shift) noexcept
    : RawDecoderBase(geometry, time_shift), last_t_(std::numeric_limits<TimeUs>::min()) {}

std::size_t Evt2Decoder::decode(std::span<const Word> words, std::span<Event> out, std::size_t& words_consumed,
                                std::vector<TriggerEvent>* triggers) {
  const Word* w = words.data();
  const Word* const w_end = w + words.size();
  Event* o = out.data();
  Event* const o_end = o + out.size();

  if (!have_time_base_) {
    w = find_time_base(words, words_consumed, [](Word v) { return (v >> 28) == evt2::kTimeHigh; });
    if (w == nullptr) return 0;
    shift_ = time_.start(*w++ & kHighMask, time_shift_enabled_);
  }

  const std::uint32_t bias = detail::bounds_bias(x_limit_, y_limit_);
  TimeUs base = time_.base;
  TimeUs last_t = last_t_;
  std::uint64_t dropped = 0;
  std::uint64_t backwards = 0;

  for (;;) {
    const auto free = static_cast<std::size_t>(o_end - o);
    if (free < kMinOutputSpace || w == w_end) break;
    // One event per word at most: the whole block fits without a per-word space check.
    const std::size_t n = std::min(static_cast<std::size_t>(w_end - w), free - kMinOutputSpace + 1);
    const Word* const block_end = w + n;
    while (w != block_end) {
      // A run of CD words, written unconditionally. Bounds and time order are accumulated
      // without branches and checked once per run; a run that fails (corrupt data only) is
      // decoded again by decode_checked().
      const Word* const run = w;
      Event* const run_out = o;
      // Stamps must not decrease within the run, nor go below the last event (clamped to 0..64).
      std::int32_t prev = last_t < base ? 0 : static_cast<std::int32_t>(std::min<TimeUs>(last_t - base, 64));
      std::uint32_t bounds = 0;
      std::int32_t order = 0;
      for (;;) {
#if defined(__SSE2__)
        const VectorRun vr = decode_cd_sse2(w, block_end, o, base, bias, prev);
        w = vr.w;
        o = vr.o;
        bounds |= vr.bounds;
        order |= vr.order;
        prev = vr.prev;
        // The scalar loop finishes the group of four the vector loop stopped at.
        const Word* const stop = std::min(block_end, w + 4);
#else
        const Word* const stop = block_end;
#endif
        for (; w != stop; ++w) {
          const std::uint32_t v = *w;
          if (v > kLastCdWord) break;
          const std::uint32_t xy = ((v >> 11) & 0x7FFu) | ((v & 0x7FFu) << 16);
          const auto ts = static_cast<std::int32_t>((v >> 22) & 63u);
          bounds |= xy + bias;
          order |= ts - prev;
          prev = ts;
          detail::put_packed(o++, xy | (std::uint64_t{v >> 28} << 32), base + ts);
        }
        if (w != stop || w == block_end) break;  // a word of another type, or the block's end
      }
      if (w != run) {
        if ((bounds & detail::kOutOfBoundsBits) != 0 || order < 0) {
          const CheckedRun c = decode_checked(run, w, run_out, base, last_t, x_limit_, y_limit_);
          o = c.o;
          last_t = c.last_t;
          dropped += c.dropped;
          backwards += c.backwards;
        } else {
          last_t = base + prev;
        }
      }
      if (w == block_end) break;
      const std::uint32_t v = *w++;
      switch (v >> 28) {
        case evt2::kTimeHigh: {
          const std::uint32_t h = v & kHighMask;
          const bool wrap = h < time_.high && (std::uint64_t{time_.high - h} << 6) >= kWrapDropUs;
          stats_.time_wraps += wrap ? 1 : 0;
          time_.advance(h, wrap);
          base = time_.base;
          others_pending_ = false;
          imu_pending_ = 0;
          break;
        }
        case evt2::kExtTrigger:
          if (triggers != nullptr) {
            triggers->push_back(TriggerEvent{base + ((v >> 22) & 63u), static_cast<std::int16_t>(v & 1u),
                                             static_cast<std::int16_t>((v >> 8) & 0x1Fu)});
          }
          others_pending_ = false;
          imu_pending_ = 0;
          break;
        case evt2::kOthers:
          ++stats_.others_words;
          others_subtype_ = v & 0xFFFFu;
          others_pending_ = true;
          imu_pending_ = 0;
          break;
        case evt2::kImu:
          ++stats_.others_words;
          others_pending_ = false;
          imu_pending_ = 5;  // an IMU sample is followed by 5 CONTINUED words
          break;
        case evt2::kContinued:
          if (others_pending_) {
            ++stats_.others_words;
            others_pending_ = false;
            if (others_subtype_ == evt2::kMasterInCdEventCount) stats_.erc_in_count += v & 0x3FFFFFu;
            if (others_subtype_ == evt2::kMasterRateControlCdEventCount) stats_.erc_out_count += v & 0x3FFFFFu;
          } else if (imu_pending_ > 0) {
            ++stats_.others_words;
            --imu_pending_;
          } else {
            ++stats_.reserved_words;
          }
          break;
        default:
          ++stats_.reserved_words;
          others_pending_ = false;
          imu_pending_ = 0;
          break;
      }
    }
  }

  last_t_ = last_t;
  return finish_decode(words, w, out, o, dropped, backwards, words_consumed);
}

// ---------------------------------------------------------------------------------------------

Evt2Encoder::Evt2Encoder(Geometry geometry, std::string file) : RawEncoderBase(geometry, std::move(file), "EVT2") {}

Evt2Encoder::Word* Evt2Encoder::advance_time(Word* p, TimeUs t) {
  return detail::advance_evt2_time(buf_, p, t, started_, high_, time_high_word);
}

void Evt2Encoder::encode(EventSpan events) {
  // One word per event, plus the TIME_HIGH words advance_time() makes room for itself.
  Word* p = reserve(buf_.data() + size_, events.size() + 64);
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    const std::uint32_t x = e.x;
    const std::uint32_t y = e.y;
    check_position(p, events_ + i, x, y);
    if (e.t != t_ || !started_) {
      check_event_time(p, events_ + i, e.t);
      if ((e.t >> 6) != high_ || !started_) {
        p = advance_time(p, e.t);
        p = reserve(p, events.size() - i);
      }
      t_ = e.t;
    }
    *p++ = ((e.p != 0 ? evt2::kCdOn : evt2::kCdOff) << 28) | static_cast<std::uint32_t>((e.t & 63) << 22) |
           (x << 11) | y;
  }
  size_ = static_cast<std::size_t>(p - buf_.data());
  events_ += events.size();
}

void Evt2Encoder::encode_trigger(const TriggerEvent& trigger) {
  Word* p = buf_.data() + size_;
  check_trigger(p, trigger, kMaxTriggerId);
  if ((trigger.t >> 6) != high_ || !started_) p = advance_time(p, trigger.t);
  t_ = trigger.t;
  p = reserve(p, 1);
  *p++ = (evt2::kExtTrigger << 28) | static_cast<std::uint32_t>((trigger.t & 63) << 22) |
         (static_cast<std::uint32_t>(trigger.id) << 8) | (trigger.p != 0 ? 1u : 0u);
  size_ = static_cast<std::size_t>(p - buf_.data());
  ++triggers_;
}

}  // namespace evlink::io
