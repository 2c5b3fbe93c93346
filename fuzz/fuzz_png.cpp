// io::DecodePngGrey on arbitrary bytes: it decodes (an 8-bit grey image of the header's size), calls
// the input another kind, or calls it corrupt with a message; nothing escapes and nothing is read
// out of bounds (ASan).
#include <cstddef>
#include <cstdint>
#include <string>

#include "io/png_grey.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  using namespace dkvins::io;
  cv::Mat img;
  std::string error;
  switch (DecodePngGrey(data, size, &img, &error)) {
    case PngGreyStatus::kDecoded:
      if (img.empty() || img.type() != CV_8UC1) __builtin_trap();
      break;
    case PngGreyStatus::kCorrupt:
      if (error.empty() || !img.empty()) __builtin_trap();
      break;
    case PngGreyStatus::kOtherKind:
      if (!img.empty()) __builtin_trap();
      break;
  }
  return 0;
}
