#include "io/png_grey.h"

#include <array>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <vector>

#include <fmt/format.h>
#include <libdeflate.h>
#include <opencv2/imgcodecs.hpp>

#include "io/png_paeth.h"

namespace dkvins::io {
namespace {

constexpr std::array<uint8_t, 8> kSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
constexpr uint32_t kMaxSide = 1u << 15;  // far above any camera; keeps h * (w + 1) small

uint32_t BigEndian32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

struct DecompressorDeleter {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};
libdeflate_decompressor* ThreadDecompressor() {
  thread_local std::unique_ptr<libdeflate_decompressor, DecompressorDeleter> d(libdeflate_alloc_decompressor());
  return d.get();
}

// Reverses one row's filter (one byte per pixel): out = raw + prediction; prior is the
// previous reconstructed row (zeros above the first). The running left pixel stays in a register:
// Sub, Average and Paeth each depend on the pixel just decoded.
bool Unfilter(uint8_t type, const uint8_t* raw, const uint8_t* prior, uint8_t* out, int w) {
  switch (type) {
    case 0:
      std::memcpy(out, raw, static_cast<size_t>(w));
      return true;
    case 1: {
      int a = 0;
      for (int x = 0; x < w; ++x) out[x] = static_cast<uint8_t>(a = (raw[x] + a) & 0xff);
      return true;
    }
    case 2:
      for (int x = 0; x < w; ++x) out[x] = static_cast<uint8_t>(raw[x] + prior[x]);
      return true;
    case 3: {
      int a = 0;
      for (int x = 0; x < w; ++x) out[x] = static_cast<uint8_t>(a = (raw[x] + ((a + prior[x]) >> 1)) & 0xff);
      return true;
    }
    case 4:
      UnfilterPaethRow(raw, prior, out, w);
      return true;
    default:
      return false;
  }
}

// What the chunks give: the image size and the concatenated IDAT data.
struct PngChunks {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> zlib;
};

// Walks the chunks after the signature: CRCs of the critical ones, the IHDR of an 8-bit grey,
// non-interlaced image (else kOtherKind: OpenCV decides), the IDATs, up to IEND.
PngGreyStatus ReadChunks(const uint8_t* data, size_t size, PngChunks* png, std::string* error) {
  auto corrupt = [&](const std::string& what) {
    *error = what;
    return PngGreyStatus::kCorrupt;
  };
  size_t pos = kSignature.size();
  bool have_header = false, have_end = false;
  while (!have_end) {
    if (size - pos < 12) return corrupt(fmt::format("PNG truncated at byte {} (no IEND chunk)", pos));
    const uint32_t length = BigEndian32(data + pos);
    const uint8_t* type = data + pos + 4;
    const std::string name(reinterpret_cast<const char*>(type), 4);
    if (length > size - pos - 12)
      return corrupt(fmt::format("PNG chunk '{}' at byte {} runs past the end of the file", name, pos));
    const uint8_t* body = type + 4;
    const uint32_t crc = BigEndian32(body + length);
    const bool critical = (type[0] & 0x20) == 0;
    if (critical && libdeflate_crc32(0, type, length + 4) != crc)
      return corrupt(fmt::format("PNG chunk '{}' at byte {}: CRC mismatch", name, pos));
    if (!have_header && name != "IHDR") return corrupt("PNG does not start with an IHDR chunk");
    if (name == "IHDR") {
      if (have_header || length != 13) return corrupt("PNG has a malformed or second IHDR chunk");
      png->width = BigEndian32(body);
      png->height = BigEndian32(body + 4);
      const uint8_t depth = body[8], colour = body[9], compression = body[10], filter = body[11], interlace = body[12];
      if (png->width == 0 || png->height == 0 || png->width > kMaxSide || png->height > kMaxSide || compression != 0 ||
          filter != 0)
        return PngGreyStatus::kOtherKind;  // OpenCV gives its own verdict
      if (depth != 8 || colour != 0 || interlace != 0) return PngGreyStatus::kOtherKind;
      have_header = true;
    } else if (name == "IDAT") {
      png->zlib.insert(png->zlib.end(), body, body + length);
    } else if (name == "IEND") {
      have_end = true;
    } else if (name == "tRNS" || name == "PLTE") {
      return PngGreyStatus::kOtherKind;  // transparency: OpenCV's conversion applies
    } else if (critical) {
      return corrupt(fmt::format("PNG has an unknown critical chunk '{}' at byte {}", name, pos));
    }
    pos += 12 + length;
  }
  if (png->zlib.empty()) return corrupt("PNG has no IDAT chunk");
  return PngGreyStatus::kDecoded;
}

// The filtered rows (a filter byte, then the pixels) of exactly height rows, or an error.
bool Inflate(const PngChunks& png, std::vector<uint8_t>* raw, std::string* error) {
  const size_t stride = static_cast<size_t>(png.width) + 1;
  raw->resize(stride * png.height);
  size_t produced = 0;
  const libdeflate_result r = libdeflate_zlib_decompress(ThreadDecompressor(), png.zlib.data(), png.zlib.size(),
                                                         raw->data(), raw->size(), &produced);
  if (r == LIBDEFLATE_INSUFFICIENT_SPACE) {
    *error = "PNG holds more image data than its size needs";
    return false;
  }
  if (r != LIBDEFLATE_SUCCESS) {
    *error = "PNG image data is not a valid zlib stream";
    return false;
  }
  if (produced != raw->size()) {
    *error = fmt::format("PNG image data ends after {} of {} rows", produced / stride, png.height);
    return false;
  }
  return true;
}

// Reverses the rows' filters into out (height x width); consecutive Paeth rows side by side.
bool UnfilterRows(const std::vector<uint8_t>& raw, int w, int h, cv::Mat* out, std::string* error) {
  const size_t stride = static_cast<size_t>(w) + 1;
  const std::vector<uint8_t> zeros(static_cast<size_t>(w), 0);
  std::vector<uint8_t> paeth_scratch;
  std::vector<const uint8_t*> paeth_raw;
  std::vector<uint8_t*> paeth_out;
  for (int y = 0; y < h;) {
    const uint8_t* row = raw.data() + static_cast<size_t>(y) * stride;
    const uint8_t* prior = y == 0 ? zeros.data() : out->ptr<uint8_t>(y - 1);
    int paeth_run = 0;
    while (y + paeth_run < h && row[static_cast<size_t>(paeth_run) * stride] == 4) ++paeth_run;
    if (paeth_run > 1) {
      paeth_raw.resize(static_cast<size_t>(paeth_run));
      paeth_out.resize(static_cast<size_t>(paeth_run));
      for (int r = 0; r < paeth_run; ++r) {
        paeth_raw[static_cast<size_t>(r)] = row + static_cast<size_t>(r) * stride + 1;
        paeth_out[static_cast<size_t>(r)] = out->ptr<uint8_t>(y + r);
      }
      UnfilterPaethRun(paeth_raw.data(), prior, paeth_out.data(), paeth_run, w, &paeth_scratch);
      y += paeth_run;
      continue;
    }
    if (!Unfilter(row[0], row + 1, prior, out->ptr<uint8_t>(y), w)) {
      *error = fmt::format("PNG row {} has filter type {} (0-4 exist)", y, row[0]);
      return false;
    }
    ++y;
  }
  return true;
}

}  // namespace

PngGreyStatus DecodePngGrey(const uint8_t* data, size_t size, cv::Mat* image, std::string* error) {
  if (size < kSignature.size() || std::memcmp(data, kSignature.data(), kSignature.size()) != 0)
    return PngGreyStatus::kOtherKind;
  PngChunks png;
  const PngGreyStatus status = ReadChunks(data, size, &png, error);
  if (status != PngGreyStatus::kDecoded) return status;
  std::vector<uint8_t> raw;
  cv::Mat out(static_cast<int>(png.height), static_cast<int>(png.width), CV_8UC1);
  if (!Inflate(png, &raw, error) || !UnfilterRows(raw, out.cols, out.rows, &out, error))
    return PngGreyStatus::kCorrupt;
  *image = out;
  return PngGreyStatus::kDecoded;
}

cv::Mat ReadGreyImageFile(const std::string& path, std::string* error) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) {
    *error = "the file is missing or unreadable";
    return {};
  }
  const std::streamoff length = in.tellg();
  std::vector<uint8_t> bytes(length > 0 ? static_cast<size_t>(length) : 0);
  in.seekg(0);
  if (!bytes.empty() && !in.read(reinterpret_cast<char*>(bytes.data()), length)) {
    *error = "the file cannot be read";
    return {};
  }
  if (bytes.empty()) {
    *error = "the file is empty";
    return {};
  }
  cv::Mat img;
  std::string png_error;
  if (DecodePngGrey(bytes.data(), bytes.size(), &img, &png_error) == PngGreyStatus::kDecoded) return img;
  try {
    img = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    *error = std::string("OpenCV cannot decode it: ") + e.what();
    return {};
  }
  if (img.empty()) *error = png_error.empty() ? "not a decodable image (truncated, or of an unknown format)" : png_error;
  return img;
}

}  // namespace dkvins::io
