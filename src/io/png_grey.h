// A fast decoder for the PNGs that EuRoC-format datasets hold: 8-bit grey, not interlaced
// (PNG specification, W3C 2003: chunks, zlib stream, the five row filters). Inflate is
// libdeflate's (2-3x zlib's speed), the unfiltering our own. libpng via cv::imread spent ~53 M
// instructions per stereo frame here (issue 14). Any other PNG kind is left to OpenCV.
#pragma once
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace dkvins::io {

enum class PngGreyStatus {
  kDecoded,     // *image holds the pixels
  kOtherKind,   // a PNG of another kind (colour, 16-bit, palette, interlaced, transparency), or not a PNG
  kCorrupt,     // an 8-bit grey PNG that cannot be decoded; *error says what and where
};

// Decodes an 8-bit grey, non-interlaced PNG held in memory. Checks the CRC of every chunk, the
// zlib stream's Adler-32, the amount of image data and the filter bytes.
PngGreyStatus DecodePngGrey(const uint8_t* data, size_t size, cv::Mat* image, std::string* error);

// The file's image in 8-bit grey: DecodePngGrey where it applies, cv::imdecode(IMREAD_GRAYSCALE)
// otherwise (and for what DecodePngGrey calls corrupt, so that OpenCV has the last word). Empty
// when neither decodes it; *error then says why.
cv::Mat ReadGreyImageFile(const std::string& path, std::string* error);

}  // namespace dkvins::io
