// Decompression of bag chunks: "none", "bz2" (libbz2) and "lz4" (ROS's roslz4 writes the LZ4
// frame format, https://github.com/lz4/lz4/blob/dev/doc/lz4_Frame_format.md: liblz4's LZ4F).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace dkvins::io {

// The most a chunk may claim to hold, uncompressed, for `compressed_size` bytes of data: larger
// claims are damage (so a corrupt size field cannot make the reader allocate gigabytes).
uint64_t MaxChunkSize(uint64_t compressed_size);

// Decompresses `data` into exactly `uncompressed_size` bytes; DataError "<where>: ..." when the
// compression is unknown, the stream is corrupt, or its length differs from the size field.
std::vector<uint8_t> DecompressChunk(const std::string& compression, const std::vector<uint8_t>& data,
                                     uint32_t uncompressed_size, const std::string& where);

}  // namespace dkvins::io
