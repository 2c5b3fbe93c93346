#include "io/rosbag/bag_chunk.h"

#include <bzlib.h>
#include <lz4frame.h>

#include <fmt/format.h>

#include "core/error.h"

namespace dkvins::io {

namespace {

void Bz2Decompress(const std::vector<uint8_t>& in, std::vector<uint8_t>* out, const std::string& where) {
  unsigned int produced = static_cast<unsigned int>(out->size());
  const int rc = BZ2_bzBuffToBuffDecompress(reinterpret_cast<char*>(out->data()), &produced,
                                            const_cast<char*>(reinterpret_cast<const char*>(in.data())),
                                            static_cast<unsigned int>(in.size()), 0, 0);
  if (rc == BZ_OUTBUFF_FULL)
    throw DataError(where + ": bz2 data decompress to more than the chunk's size field (" + std::to_string(out->size()) + " bytes)");
  if (rc != BZ_OK) throw DataError(fmt::format("{}: bz2 data are corrupt (libbz2 error {})", where, rc));
  if (produced != out->size())
    throw DataError(fmt::format("{}: bz2 data decompress to {} bytes, the chunk's size field says {}", where, produced,
                                out->size()));
}

void Lz4Decompress(const std::vector<uint8_t>& in, std::vector<uint8_t>* out, const std::string& where) {
  LZ4F_dctx* ctx = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION)))
    throw DataError(where + ": cannot create an LZ4 decompression context");
  size_t in_pos = 0, out_pos = 0, hint = 1;
  std::string error;
  while (hint != 0 && error.empty()) {
    size_t in_n = in.size() - in_pos, out_n = out->size() - out_pos;
    if (in_n == 0) {
      error = "lz4 frame ends early (truncated chunk)";
      break;
    }
    hint = LZ4F_decompress(ctx, out->data() + out_pos, &out_n, in.data() + in_pos, &in_n, nullptr);
    if (LZ4F_isError(hint)) error = std::string("lz4 data are corrupt: ") + LZ4F_getErrorName(hint);
    in_pos += in_n;
    out_pos += out_n;
    if (error.empty() && hint != 0 && in_n == 0 && out_n == 0)
      error = "lz4 data decompress to more than the chunk's size field (" + std::to_string(out->size()) + " bytes)";
  }
  LZ4F_freeDecompressionContext(ctx);
  if (!error.empty()) throw DataError(where + ": " + error);
  if (out_pos != out->size())
    throw DataError(fmt::format("{}: lz4 data decompress to {} bytes, the chunk's size field says {}", where, out_pos,
                                out->size()));
}

}  // namespace

uint64_t MaxChunkSize(uint64_t compressed_size) {
  // LZ4's and bzip2's best ratios on image/IMU data are far below 255:1; 1 GiB caps any chunk.
  constexpr uint64_t kAbsolute = 1ull << 30;
  return std::min<uint64_t>(kAbsolute, compressed_size * 255 + 4096);
}

std::vector<uint8_t> DecompressChunk(const std::string& compression, const std::vector<uint8_t>& data,
                                     uint32_t uncompressed_size, const std::string& where) {
  if (compression == "none") {
    if (data.size() != uncompressed_size)
      throw DataError(fmt::format("{}: uncompressed chunk holds {} bytes, its size field says {}", where, data.size(),
                                  uncompressed_size));
    return data;
  }
  if (compression != "bz2" && compression != "lz4")
    throw DataError(where + ": unknown chunk compression '" + compression + "' (supported: none, bz2, lz4)");
  if (uncompressed_size > MaxChunkSize(data.size()))
    throw DataError(fmt::format("{}: chunk claims {} bytes uncompressed from {} compressed: damaged size field", where,
                                uncompressed_size, data.size()));
  std::vector<uint8_t> out(uncompressed_size);
  if (compression == "bz2")
    Bz2Decompress(data, &out, where);
  else
    Lz4Decompress(data, &out, where);
  return out;
}

}  // namespace dkvins::io
