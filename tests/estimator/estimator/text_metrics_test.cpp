#include "evlink/estimator/text_metrics.hpp"

#include <gtest/gtest.h>

#include <random>
#include <string>

namespace evlink::estimator {
namespace {

std::string random_text(std::mt19937_64& rng, std::size_t n) {
  static const std::string alphabet = "abcdefgh ijklmn opqrst uvwxyz ABC.,;'";
  std::uniform_int_distribution<std::size_t> u(0, alphabet.size() - 1);
  std::string s(n, ' ');
  for (char& c : s) c = alphabet[u(rng)];
  return s;
}

// Edit distance by the plain two-row recurrence, as an independent oracle for the alignment.
std::size_t reference_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

TEST(TextMetrics, AlignmentIsAMinimumEditScriptOverRandomPairs) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<std::size_t> len(0, 40);
  for (int trial = 0; trial < 1000; ++trial) {
    const std::string a = random_text(rng, len(rng));
    std::string b = a;
    // Mutate: substitutions, deletions, insertions.
    std::uniform_int_distribution<int> nmut(0, 6);
    for (int k = nmut(rng); k > 0; --k) {
      std::uniform_int_distribution<int> kind(0, 2);
      const std::size_t pos = b.empty() ? 0 : std::uniform_int_distribution<std::size_t>(0, b.size() - 1)(rng);
      switch (kind(rng)) {
        case 0: if (!b.empty()) b[pos] = 'Z'; break;
        case 1: if (!b.empty()) b.erase(pos, 1); break;
        default: b.insert(pos, 1, '#'); break;
      }
    }
    const std::vector<AlignedPair> ops = align_text(a, b);
    // Replaying the script reproduces both strings, and its cost is the edit distance.
    std::string ra, rb;
    std::size_t cost = 0;
    for (const AlignedPair& op : ops) {
      if (op.sent_index >= 0) ra += a[static_cast<std::size_t>(op.sent_index)];
      if (op.decoded_index >= 0) rb += b[static_cast<std::size_t>(op.decoded_index)];
      if (op.op != EditOp::kMatch) ++cost;
      if (op.op == EditOp::kMatch) {
        ASSERT_EQ(a[static_cast<std::size_t>(op.sent_index)], b[static_cast<std::size_t>(op.decoded_index)]);
      }
    }
    ASSERT_EQ(ra, a);
    ASSERT_EQ(rb, b);
    ASSERT_EQ(cost, reference_distance(a, b));
    const TextScore s = score_text(a, b);
    ASSERT_EQ(s.edit_distance, cost);
    ASSERT_GE(s.character_accuracy, 0.0);
    ASSERT_LE(s.character_accuracy, 1.0);
    ASSERT_LE(s.bit_error_rate, 1.0);
    ASSERT_LE(s.correct_words, s.sent_words);
  }
}

TEST(TextMetrics, PerfectDecodeScoresOne) {
  const TextScore s = score_text("Shall I compare thee", "Shall I compare thee");
  EXPECT_EQ(s.edit_distance, 0u);
  EXPECT_DOUBLE_EQ(s.character_accuracy, 1.0);
  EXPECT_DOUBLE_EQ(s.word_accuracy, 1.0);
  EXPECT_DOUBLE_EQ(s.bit_error_rate, 0.0);
  EXPECT_EQ(s.sent_words, 4u);
}

TEST(TextMetrics, OneDroppedCharacterCostsOnlyItsWord) {
  // Without alignment, every word after "compare" would be shifted and wrong.
  const TextScore s = score_text("Shall I compare thee to a summer's day", "Shall I compre thee to a summer's day");
  EXPECT_EQ(s.edit_distance, 1u);
  EXPECT_EQ(s.sent_words, 8u);
  EXPECT_EQ(s.correct_words, 7u);
}

TEST(TextMetrics, InsertedCharacterInsideAWordMakesItWrong) {
  const TextScore s = score_text("abc def", "abxc def");
  EXPECT_EQ(s.correct_words, 1u);
  // An insertion at a word boundary (in the space run) spoils neither word.
  const TextScore t = score_text("abc def", "abc  def");
  EXPECT_EQ(t.correct_words, 2u);
}

TEST(TextMetrics, SubstitutionBitErrorsAreTheFrameHammingDistance) {
  // 'A' = 1000001 and 'C' = 1000011 differ in one data bit and in the parity bit (7E2).
  const TextScore s = score_text("A", "C");
  EXPECT_EQ(s.bit_errors, 2u);
  EXPECT_EQ(s.sent_bits, 11u);
}

TEST(TextMetrics, EmptyDecodeScoresZero) {
  const TextScore s = score_text("hello world", "");
  EXPECT_DOUBLE_EQ(s.character_accuracy, 0.0);
  EXPECT_DOUBLE_EQ(s.word_accuracy, 0.0);
  EXPECT_DOUBLE_EQ(s.bit_error_rate, 1.0);
}

TEST(TextMetrics, SideBySideMarksErrors) {
  const std::string view = side_by_side("abcd", "abxd");
  EXPECT_NE(view.find("sent    abcd"), std::string::npos);
  EXPECT_NE(view.find("decoded abxd"), std::string::npos);
  EXPECT_NE(view.find("  ^"), std::string::npos);
}

}  // namespace
}  // namespace evlink::estimator
