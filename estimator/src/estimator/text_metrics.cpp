#include "evlink/estimator/text_metrics.hpp"

#include <algorithm>
#include <array>
#include <cstdint>

namespace evlink::estimator {

std::vector<AlignedPair> align_text(std::string_view sent, std::string_view decoded) {
  const std::size_t n = sent.size();
  const std::size_t m = decoded.size();
  // Full DP table for the traceback: (n+1)·(m+1) distances.
  std::vector<std::uint32_t> d((n + 1) * (m + 1));
  auto at = [m](std::size_t i, std::size_t j) { return i * (m + 1) + j; };
  for (std::size_t i = 0; i <= n; ++i) d[at(i, 0)] = static_cast<std::uint32_t>(i);
  for (std::size_t j = 0; j <= m; ++j) d[at(0, j)] = static_cast<std::uint32_t>(j);
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const std::uint32_t sub = d[at(i - 1, j - 1)] + (sent[i - 1] == decoded[j - 1] ? 0u : 1u);
      const std::uint32_t del = d[at(i - 1, j)] + 1u;
      const std::uint32_t ins = d[at(i, j - 1)] + 1u;
      d[at(i, j)] = std::min({sub, del, ins});
    }
  }
  std::vector<AlignedPair> ops;
  ops.reserve(std::max(n, m));
  std::size_t i = n, j = m;
  while (i > 0 || j > 0) {
    // Prefer the diagonal on ties so that substitutions, not delete+insert pairs, are reported.
    if (i > 0 && j > 0 && d[at(i, j)] == d[at(i - 1, j - 1)] + (sent[i - 1] == decoded[j - 1] ? 0u : 1u)) {
      ops.push_back({sent[i - 1] == decoded[j - 1] ? EditOp::kMatch : EditOp::kSubstitute,
                     static_cast<int>(i - 1), static_cast<int>(j - 1)});
      --i;
      --j;
    } else if (i > 0 && d[at(i, j)] == d[at(i - 1, j)] + 1u) {
      ops.push_back({EditOp::kDelete, static_cast<int>(i - 1), -1});
      --i;
    } else {
      ops.push_back({EditOp::kInsert, -1, static_cast<int>(j - 1)});
      --j;
    }
  }
  std::reverse(ops.begin(), ops.end());
  return ops;
}

namespace {

bool is_space(char c) { return c == ' ' || c == '\n' || c == '\t' || c == '\r'; }

// Frame of one character; characters outside the payload width (which the decoder cannot have
// produced, but a sent text may hold) are masked to it rather than rejected.
std::array<std::uint8_t, kMaxFrameBits> frame_of(char c, FrameFormat framing) {
  const unsigned limit = FrameLayout::of(framing).value_limit();
  return encode_char(static_cast<std::uint8_t>(static_cast<unsigned char>(c) & (limit - 1U)), framing);
}

std::size_t hamming(const std::array<std::uint8_t, kMaxFrameBits>& a, const std::array<std::uint8_t, kMaxFrameBits>& b,
                    std::size_t bits) {
  std::size_t e = 0;
  for (std::size_t k = 0; k < bits; ++k) e += (a[k] != b[k]) ? 1u : 0u;
  return e;
}

}  // namespace

TextScore score_text(std::string_view sent, std::string_view decoded, FrameFormat framing) {
  TextScore s;
  s.sent_chars = sent.size();
  s.decoded_chars = decoded.size();
  const std::vector<AlignedPair> ops = align_text(sent, decoded);

  // Per sent character: aligned to an equal decoded character?  Per gap between sent characters
  // i-1 and i: was a decoded character inserted there?
  std::vector<std::uint8_t> good(sent.size(), 0);
  std::vector<std::uint8_t> inserted_before(sent.size() + 1, 0);
  int next_sent = 0;
  const std::size_t frame_bits = static_cast<std::size_t>(FrameLayout::of(framing).bits_per_char());
  for (const AlignedPair& op : ops) {
    switch (op.op) {
      case EditOp::kMatch:
        good[static_cast<std::size_t>(op.sent_index)] = 1;
        next_sent = op.sent_index + 1;
        break;
      case EditOp::kSubstitute: {
        ++s.edit_distance;
        s.bit_errors += hamming(frame_of(sent[static_cast<std::size_t>(op.sent_index)], framing),
                                frame_of(decoded[static_cast<std::size_t>(op.decoded_index)], framing), frame_bits);
        next_sent = op.sent_index + 1;
        break;
      }
      case EditOp::kDelete:
        ++s.edit_distance;
        s.bit_errors += frame_bits;
        next_sent = op.sent_index + 1;
        break;
      case EditOp::kInsert:
        ++s.edit_distance;
        s.bit_errors += frame_bits;
        inserted_before[static_cast<std::size_t>(next_sent)] = 1;
        break;
    }
  }

  for (std::size_t i = 0; i < sent.size();) {
    if (is_space(sent[i])) {
      ++i;
      continue;
    }
    std::size_t end = i;
    bool ok = true;
    while (end < sent.size() && !is_space(sent[end])) {
      ok = ok && good[end] != 0;
      if (end > i && inserted_before[end] != 0) ok = false;  // extra character inside the word
      ++end;
    }
    ++s.sent_words;
    s.correct_words += ok ? 1u : 0u;
    i = end;
  }

  s.sent_bits = sent.size() * frame_bits;
  if (!sent.empty()) {
    s.character_accuracy =
        std::max(0.0, 1.0 - static_cast<double>(s.edit_distance) / static_cast<double>(sent.size()));
    s.bit_error_rate = std::min(1.0, static_cast<double>(s.bit_errors) / static_cast<double>(s.sent_bits));
  }
  s.word_accuracy = s.sent_words > 0 ? static_cast<double>(s.correct_words) / static_cast<double>(s.sent_words) : 0.0;
  return s;
}

std::string side_by_side(std::string_view sent, std::string_view decoded, std::size_t width) {
  const std::vector<AlignedPair> ops = align_text(sent, decoded);
  std::string top, bottom, marks, out;
  auto printable = [](char c) { return (c == '\n' || c == '\r' || c == '\t') ? ' ' : (static_cast<unsigned char>(c) < 0x20 ? '?' : c); };
  auto flush = [&] {
    out += "sent    " + top + "\ndecoded " + bottom + "\n        " + marks + "\n";
    top.clear();
    bottom.clear();
    marks.clear();
  };
  for (const AlignedPair& op : ops) {
    const char a = op.sent_index >= 0 ? printable(sent[static_cast<std::size_t>(op.sent_index)]) : ' ';
    const char b = op.decoded_index >= 0 ? printable(decoded[static_cast<std::size_t>(op.decoded_index)]) : ' ';
    top += a;
    bottom += b;
    marks += op.op == EditOp::kMatch ? ' ' : op.op == EditOp::kSubstitute ? '^' : op.op == EditOp::kDelete ? '-' : '+';
    if (top.size() >= width) flush();
  }
  if (!top.empty()) flush();
  return out;
}

}  // namespace evlink::estimator
