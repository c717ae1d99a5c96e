// Scores for a decoded message against the sent one (defined in docs/metrics.md).
//
// The decoded text is first aligned to the sent text by a minimum-edit (Levenshtein) alignment, so
// that one dropped or inserted character costs one character and at most the word it falls in,
// instead of shifting every later character and word.
//   character accuracy = max(0, 1 − edit_distance / |sent|)               (1 − CER)
//   word accuracy      = correctly decoded sent words / sent words        (the paper's "accuracy")
//                        a sent word (maximal run of non-space characters) is correct when every
//                        one of its characters is aligned to an equal decoded character and no
//                        decoded character is inserted inside it
//   bit error rate     = bit errors / (|sent| · bits per frame), over the aligned frames:
//                        substitution → Hamming distance of the two frames, deletion or insertion →
//                        a whole frame of errors; capped at 1
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "evlink/estimator/framing.hpp"

namespace evlink::estimator {

enum class EditOp : unsigned char { kMatch, kSubstitute, kDelete /*sent char missing*/, kInsert /*extra decoded char*/ };

/// One step of the alignment. sent_index / decoded_index are -1 where the op has no character there.
struct AlignedPair {
  EditOp op = EditOp::kMatch;
  int sent_index = -1;
  int decoded_index = -1;
};

/// Minimum-edit alignment of decoded to sent (unit costs), in reading order. O(|sent|·|decoded|)
/// time and memory for the traceback; meant for messages (kilobytes), not megabytes.
[[nodiscard]] std::vector<AlignedPair> align_text(std::string_view sent, std::string_view decoded);

struct TextScore {
  std::size_t sent_chars = 0;
  std::size_t decoded_chars = 0;
  std::size_t edit_distance = 0;
  std::size_t sent_words = 0;
  std::size_t correct_words = 0;
  std::size_t bit_errors = 0;
  std::size_t sent_bits = 0;
  double character_accuracy = 0.0;  ///< 1 − CER, in [0, 1]
  double word_accuracy = 0.0;       ///< in [0, 1]
  double bit_error_rate = 0.0;      ///< in [0, 1]
};

/// Scores decoded against sent; `framing` sets the bit layout used for the bit error rate.
[[nodiscard]] TextScore score_text(std::string_view sent, std::string_view decoded,
                                   FrameFormat framing = FrameFormat::kUart7E2MsbFirst);

/// Sent and decoded text one above the other, with a marker line under each pair of lines:
/// '^' substitution, '-' missing character, '+' inserted character (the paper's text comparison).
[[nodiscard]] std::string side_by_side(std::string_view sent, std::string_view decoded, std::size_t width = 72);

}  // namespace evlink::estimator
