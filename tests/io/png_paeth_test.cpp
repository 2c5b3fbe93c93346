// Runs of Paeth rows decoded side by side (16 at a time with SSE2, 4 at a time, single rows)
// against the one-row reference chained row by row, on both paths, on rows that make every choice and tie of the predictor, and the extremes
// where |p - c| passes 255.
#include "io/png_paeth.h"

#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace dkvins::io {
namespace {

using Rows = std::vector<std::vector<uint8_t>>;

Rows RandomRows(int n, int w, uint32_t seed, bool extremes) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255), pick(0, 3);
  Rows rows(static_cast<size_t>(n), std::vector<uint8_t>(static_cast<size_t>(w)));
  for (auto& row : rows)
    for (auto& v : row) v = static_cast<uint8_t>(extremes ? std::vector<int>{0, 1, 254, 255}[pick(rng)] : byte(rng));
  return rows;
}

Rows ReferenceRowByRow(const Rows& raw, const std::vector<uint8_t>& prior, int w) {
  Rows out(raw.size(), std::vector<uint8_t>(static_cast<size_t>(w)));
  for (size_t r = 0; r < raw.size(); ++r)
    UnfilterPaethRow(raw[r].data(), r == 0 ? prior.data() : out[r - 1].data(), out[r].data(), w);
  return out;
}

Rows UnfilterAsRun(const Rows& raw, const std::vector<uint8_t>& prior, int w, bool scalar = false) {
  Rows out(raw.size(), std::vector<uint8_t>(static_cast<size_t>(w), 0xAA));
  std::vector<const uint8_t*> raw_rows;
  std::vector<uint8_t*> out_rows;
  for (size_t r = 0; r < raw.size(); ++r) {
    raw_rows.push_back(raw[r].data());
    out_rows.push_back(out[r].data());
  }
  const int n = static_cast<int>(raw.size());
  std::vector<uint8_t> scratch;
  if (scalar)
    UnfilterPaethRunScalar(raw_rows.data(), prior.data(), out_rows.data(), n, w);
  else
    UnfilterPaethRun(raw_rows.data(), prior.data(), out_rows.data(), n, w, &scratch);
  return out;
}

TEST(PngPaeth, RunsOfEveryLengthEqualTheRowByRowReferenceOnBothPaths) {
  for (const int n : {1, 2, 3, 4, 5, 15, 16, 17, 20, 31, 32, 33, 40})
    for (const int w : {1, 2, 3, 15, 16, 17, 31, 32, 33, 100, 752})
      for (const bool extremes : {false, true})
        for (uint32_t seed = 0; seed < 2; ++seed) {
          const Rows raw = RandomRows(n, w, seed, extremes);
          const std::vector<uint8_t> prior = RandomRows(1, w, seed + 100, extremes)[0];
          const Rows expected = ReferenceRowByRow(raw, prior, w);
          ASSERT_EQ(UnfilterAsRun(raw, prior, w), expected) << n << " rows, width " << w << " extremes " << extremes;
          ASSERT_EQ(UnfilterAsRun(raw, prior, w, /*scalar=*/true), expected) << "scalar, " << n << " rows, width " << w;
        }
}

TEST(PngPaeth, ZeroRowAboveAndZeroFilteredBytesGiveZeros) {
  const int w = 40;
  const Rows raw(33, std::vector<uint8_t>(w, 0));
  EXPECT_EQ(UnfilterAsRun(raw, std::vector<uint8_t>(w, 0), w), raw);
}

// The scratch buffer keeps what an earlier call left in it (here 0xFF, as from a wider image): the
// skewed rows' zero margins must be written again.
TEST(PngPaeth, ScratchLeftByAnotherCallGivesTheSameRows) {
  const int w = 37;
  const Rows raw = RandomRows(33, w, 5, false);
  const std::vector<uint8_t> prior = RandomRows(1, w, 6, false)[0];
  std::vector<const uint8_t*> raw_rows;
  std::vector<uint8_t*> out_rows;
  Rows out(raw.size(), std::vector<uint8_t>(static_cast<size_t>(w)));
  for (size_t r = 0; r < raw.size(); ++r) {
    raw_rows.push_back(raw[r].data());
    out_rows.push_back(out[r].data());
  }
  std::vector<uint8_t> scratch(1 << 16, 0xFF);
  UnfilterPaethRun(raw_rows.data(), prior.data(), out_rows.data(), static_cast<int>(raw.size()), w, &scratch);
  EXPECT_EQ(out, ReferenceRowByRow(raw, prior, w));
}

// The reference itself, on hand-computed pixels: a = left, b = up, c = upper left.
TEST(PngPaeth, OneRowFollowsThePredictorsTieOrder) {
  // Row above: 10 20 30. Raw 5 0 0 -> x0: a = c = 0, b = 10: pa = 10, pb = 0, pc = 10 -> b, 15.
  // x1: a = 15, b = 20, c = 10: pa = 10, pb = 5, pc = 15 -> b, 20. x2: a = 20, b = 30, c = 20:
  // pa = 10, pb = 0, pc = 10 -> b, 30.
  const std::vector<uint8_t> prior = {10, 20, 30}, raw = {5, 0, 0};
  std::vector<uint8_t> out(3);
  UnfilterPaethRow(raw.data(), prior.data(), out.data(), 3);
  EXPECT_EQ(out, (std::vector<uint8_t>{15, 20, 30}));
  // Ties go to a: above all 7 and left 7 -> pa = pb = pc = 0 after the first pixel, prediction a.
  const std::vector<uint8_t> flat = {7, 7, 7}, ones = {7, 1, 1};
  UnfilterPaethRow(ones.data(), flat.data(), out.data(), 3);
  // x0: a = c = 0, b = 7: pa = 7, pb = 0, pc = 7 -> b = 7, out 14. x1: a = 14, b = 7, c = 7:
  // pa = 0 -> a, out 15. x2: a = 15, b = c = 7: pa = 0 -> a, out 16.
  EXPECT_EQ(out, (std::vector<uint8_t>{14, 15, 16}));
}

}  // namespace
}  // namespace dkvins::io
