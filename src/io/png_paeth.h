// Reversing PNG's Paeth filter (filter type 4, PNG specification 9.4) for one byte per pixel:
// out = raw + the one of left a, up b, upper left c closest to a + b - c (ties: a, b, c).
// Within a row each pixel waits for the one to its left, so speed comes from rows side by side:
// row r + 1 lags one pixel behind row r, whose pixel above it needs (a skewed wavefront).
#pragma once
#include <cstdint>
#include <vector>

namespace dkvins::io {

// One row; prior is the reconstructed row above (zeros above the first row).
void UnfilterPaethRow(const uint8_t* raw, const uint8_t* prior, uint8_t* out, int w);

// n consecutive Paeth rows: raw[r] / out[r] for r < n, prior the row above raw[0]'s. With SSE2,
// 16 rows at a time, each in one byte lane of a vector (about 7 instructions per pixel with the
// transposes, against ~45 one row at a time; callgrind); then four scalar rows at a time, then single
// rows. scratch: reused between calls.
void UnfilterPaethRun(const uint8_t* const* raw, const uint8_t* prior, uint8_t* const* out, int n, int w,
                      std::vector<uint8_t>* scratch);
// The same without SSE2 (what other builds run), callable everywhere.
void UnfilterPaethRunScalar(const uint8_t* const* raw, const uint8_t* prior, uint8_t* const* out, int n, int w);

}  // namespace dkvins::io
