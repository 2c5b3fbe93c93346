#include "io/rosbag/bag_records.h"

#include <cstring>

#include <fmt/format.h>

#include "core/error.h"
#include "io/rosbag/byte_reader.h"

namespace dkvins::io {

const char* BagOpName(uint8_t op) {
  switch (static_cast<BagOp>(op)) {
    case BagOp::kMessageData: return "message data";
    case BagOp::kBagHeader: return "bag header";
    case BagOp::kIndexData: return "index data";
    case BagOp::kChunk: return "chunk";
    case BagOp::kChunkInfo: return "chunk info";
    case BagOp::kConnection: return "connection";
  }
  return "unknown";
}

BagHeaderFields BagHeaderFields::Parse(const uint8_t* data, size_t size, const std::string& where) {
  BagHeaderFields h;
  h.where_ = where;
  ByteReader r(data, size, where);
  while (r.remaining() > 0) {
    uint32_t len = 0;
    const uint8_t* f = r.Block("header field", &len);
    const void* eq = std::memchr(f, '=', len);
    if (!eq) throw DataError(where + ": header field without '=' (damaged record header)");
    const size_t name_len = static_cast<const uint8_t*>(eq) - f;
    h.fields_[std::string(reinterpret_cast<const char*>(f), name_len)] =
        std::string(reinterpret_cast<const char*>(f) + name_len + 1, len - name_len - 1);
  }
  return h;
}

const std::string& BagHeaderFields::Raw(const std::string& name, size_t expected_size) const {
  auto it = fields_.find(name);
  if (it == fields_.end()) throw DataError(where_ + ": record header has no field '" + name + "'");
  if (expected_size > 0 && it->second.size() != expected_size)
    throw DataError(fmt::format("{}: header field '{}' has {} bytes, expected {}", where_, name, it->second.size(),
                                expected_size));
  return it->second;
}

uint8_t BagHeaderFields::Op() const { return static_cast<uint8_t>(Raw("op", 1)[0]); }

uint32_t BagHeaderFields::U32(const std::string& name) const {
  uint32_t v;
  std::memcpy(&v, Raw(name, 4).data(), 4);
  return v;
}

uint64_t BagHeaderFields::U64(const std::string& name) const {
  uint64_t v;
  std::memcpy(&v, Raw(name, 8).data(), 8);
  return v;
}

Timestamp BagHeaderFields::Time(const std::string& name) const { return BagTimeToNs(U64(name)); }

std::string BagHeaderFields::Str(const std::string& name) const { return Raw(name, 0); }

std::string BagHeaderFields::StrOr(const std::string& name, const std::string& fallback) const {
  return Has(name) ? Raw(name, 0) : fallback;
}

Timestamp BagTimeToNs(uint64_t raw) {
  const auto secs = static_cast<Timestamp>(raw & 0xffffffffu), nsecs = static_cast<Timestamp>(raw >> 32);
  return secs * 1'000'000'000 + nsecs;
}

BagFile::BagFile(const std::string& path) : path_(path), in_(path, std::ios::binary) {
  if (!in_) throw DataError(path + ": cannot open the bag file");
  in_.seekg(0, std::ios::end);
  size_ = static_cast<uint64_t>(in_.tellg());
}

void BagFile::Read(uint64_t offset, size_t n, void* out) {
  if (offset > size_ || n > size_ - offset)
    throw DataError(fmt::format("{}: offset {}: {} bytes needed past the end of the file ({} bytes): truncated bag?",
                                path_, offset, n, size_));
  in_.clear();
  in_.seekg(static_cast<std::streamoff>(offset));
  in_.read(static_cast<char*>(out), static_cast<std::streamsize>(n));
  if (!in_) throw DataError(fmt::format("{}: offset {}: read of {} bytes failed", path_, offset, n));
}

std::vector<uint8_t> BagFile::ReadBytes(uint64_t offset, size_t n) {
  std::vector<uint8_t> b(n);
  if (n > 0) Read(offset, n, b.data());
  return b;
}

BagRecord BagFile::ReadRecord(uint64_t offset) {
  const std::string where = fmt::format("{}: record at offset {}", path_, offset);
  uint32_t header_len = 0, data_len = 0;
  Read(offset, 4, &header_len);
  if (header_len > kMaxBagHeaderSize)
    throw DataError(fmt::format("{}: header length {} is implausible (damaged bag)", where, header_len));
  BagRecord rec;
  rec.offset = offset;
  const std::vector<uint8_t> header = ReadBytes(offset + 4, header_len);
  rec.header = BagHeaderFields::Parse(header.data(), header.size(), where);
  Read(offset + 4 + header_len, 4, &data_len);
  rec.data_offset = offset + 8 + header_len;
  rec.data_size = data_len;
  if (rec.data_offset > size_ || data_len > size_ - rec.data_offset)
    throw DataError(fmt::format("{} ({}): data length {} runs past the end of the file ({} bytes): truncated bag?",
                                where, BagOpName(rec.header.Has("op") ? rec.header.Op() : 0), data_len, size_));
  return rec;
}

BagRecord ParseRecordInBuffer(const std::vector<uint8_t>& buf, uint64_t offset, const std::string& where_chunk) {
  const std::string where = fmt::format("{}, record at chunk offset {}", where_chunk, offset);
  if (offset > buf.size()) throw DataError(where + ": offset past the end of the chunk (" + std::to_string(buf.size()) + " bytes)");
  ByteReader r(buf.data() + offset, buf.size() - offset, where);
  uint32_t header_len = 0;
  const uint8_t* header = r.Block("record header", &header_len);
  BagRecord rec;
  rec.offset = offset;
  rec.header = BagHeaderFields::Parse(header, header_len, where);
  uint32_t data_len = 0;
  r.Block("record data", &data_len);
  rec.data_offset = offset + 8 + header_len;
  rec.data_size = data_len;
  return rec;
}

}  // namespace dkvins::io
