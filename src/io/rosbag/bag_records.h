// Records of the ROS bag format 2.0 (http://wiki.ros.org/Bags/Format/2.0), read from a file or
// from a decompressed chunk. A record is: uint32 header_len, header, uint32 data_len, data. The
// header is a sequence of fields: uint32 field_len, then "name=value" (value: raw bytes,
// little-endian integers). Op codes (header field "op", one byte):
//   0x03 bag header   index_pos (u64), conn_count (u32), chunk_count (u32); data: padding
//   0x05 chunk        compression ("none" | "bz2" | "lz4"), size (u32, uncompressed); data: records
//   0x04 index data   ver (u32 = 1), conn (u32), count (u32); data: count x (time u64, offset u32)
//   0x07 connection   conn (u32), topic; data: a header with topic, type, md5sum, message_definition
//   0x02 message data conn (u32), time (u64); data: the serialized message
//   0x06 chunk info   ver (u32 = 1), chunk_pos (u64), start_time, end_time (u64), count (u32);
//                     data: count x (conn u32, count u32)
// A time is uint32 seconds then uint32 nanoseconds.
#pragma once
#include <cstdint>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "core/time.h"

namespace dkvins::io {

enum class BagOp : uint8_t {
  kMessageData = 0x02,
  kBagHeader = 0x03,
  kIndexData = 0x04,
  kChunk = 0x05,
  kChunkInfo = 0x06,
  kConnection = 0x07,
};
const char* BagOpName(uint8_t op);

// A record header holds a few short fields, a connection header the message definition (a few
// KiB, tens for nested types): anything larger is damage, not data.
constexpr uint32_t kMaxBagHeaderSize = 16u << 20;  // "chunk", ... or "unknown"

// The fields of a record header (or of a connection's data block, which has the same layout).
class BagHeaderFields {
 public:
  // Throws DataError "<where>: ..." on a field running past the end or without '='.
  static BagHeaderFields Parse(const uint8_t* data, size_t size, const std::string& where);

  bool Has(const std::string& name) const { return fields_.count(name) > 0; }
  uint8_t Op() const;  // the "op" field; DataError when absent
  uint32_t U32(const std::string& name) const;
  uint64_t U64(const std::string& name) const;
  Timestamp Time(const std::string& name) const;  // ns
  std::string Str(const std::string& name) const;
  std::string StrOr(const std::string& name, const std::string& fallback) const;
  const std::string& where() const { return where_; }

 private:
  const std::string& Raw(const std::string& name, size_t expected_size) const;
  std::map<std::string, std::string> fields_;
  std::string where_;
};

Timestamp BagTimeToNs(uint64_t raw);  // secs in the low 32 bits, nsecs in the high 32 bits

// A record's parsed header and where its data lie (offsets in the file or the chunk buffer).
struct BagRecord {
  uint64_t offset = 0;       // of the record's first byte
  BagHeaderFields header;
  uint64_t data_offset = 0;
  uint32_t data_size = 0;
  uint64_t end() const { return data_offset + data_size; }
};

// Random access to a bag file; every record is bounds-checked against the file size.
class BagFile {
 public:
  explicit BagFile(const std::string& path);  // DataError when it cannot be opened
  const std::string& path() const { return path_; }
  uint64_t size() const { return size_; }
  void Read(uint64_t offset, size_t n, void* out);  // DataError past the end
  std::vector<uint8_t> ReadBytes(uint64_t offset, size_t n);
  BagRecord ReadRecord(uint64_t offset);  // header parsed, data left in the file

 private:
  std::string path_;
  std::ifstream in_;
  uint64_t size_ = 0;
};

// A record inside a decompressed chunk; `where` names the chunk in errors.
BagRecord ParseRecordInBuffer(const std::vector<uint8_t>& buf, uint64_t offset, const std::string& where);

}  // namespace dkvins::io
