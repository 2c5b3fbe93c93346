#include "io/rosbag/bag_reader.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include <fmt/format.h>

#include "core/error.h"
#include "io/rosbag/bag_chunk.h"
#include "io/rosbag/byte_reader.h"

namespace dkvins::io {

namespace {
constexpr char kMagic[] = "#ROSBAG V2.0\n";
constexpr size_t kMagicSize = sizeof(kMagic) - 1;
constexpr size_t kCachedChunks = 3;  // chunks overlapping in time are read alternately

void ExpectOp(const BagRecord& rec, BagOp op, const std::string& where) {
  const uint8_t got = rec.header.Op();
  if (got != static_cast<uint8_t>(op))
    throw DataError(fmt::format("{}: expected a {} record (op 0x{:02x}), found op 0x{:02x} ({})", where,
                                BagOpName(static_cast<uint8_t>(op)), static_cast<int>(op), got, BagOpName(got)));
}
}  // namespace

bool IsRosbagPath(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::path(path).extension() == ".bag") return true;
  if (!std::filesystem::is_regular_file(path, ec)) return false;
  char head[8] = {};
  std::ifstream(path, std::ios::binary).read(head, sizeof(head));
  return std::memcmp(head, "#ROSBAG ", sizeof(head)) == 0;
}

std::unique_ptr<BagReader> BagReader::Open(const std::string& path) {
  std::unique_ptr<BagReader> b(new BagReader(path));
  uint64_t index_pos = 0;
  uint32_t conn_count = 0, chunk_count = 0;
  b->ReadBagHeader(&index_pos, &conn_count, &chunk_count);
  b->ReadIndexSection(index_pos, conn_count, chunk_count);
  std::stable_sort(b->index_.begin(), b->index_.end(),
                   [](const BagMessageRef& x, const BagMessageRef& y) { return x.time < y.time; });
  return b;
}

void BagReader::ReadBagHeader(uint64_t* index_pos, uint32_t* conn_count, uint32_t* chunk_count) {
  const std::string& p = file_.path();
  char magic[kMagicSize] = {};
  if (file_.size() < kMagicSize) throw DataError(p + ": not a ROS bag (shorter than the '#ROSBAG V2.0' line)");
  file_.Read(0, kMagicSize, magic);
  if (std::memcmp(magic, kMagic, kMagicSize) != 0) {
    if (std::memcmp(magic, "#ROSBAG V", 9) == 0)
      throw DataError(p + ": ROS bag format '" + std::string(magic + 9, 3) +
                      "' is not supported (only 2.0, written since ROS C Turtle; `rosbag fix` converts older bags)");
    throw DataError(p + ": not a ROS bag (it does not start with '#ROSBAG V2.0'; ROS 2 bags are folders with a "
                        "metadata.yaml and are not supported)");
  }
  const BagRecord h = file_.ReadRecord(kMagicSize);
  ExpectOp(h, BagOp::kBagHeader, p + ": first record");
  *index_pos = h.header.U64("index_pos");
  *conn_count = h.header.U32("conn_count");
  *chunk_count = h.header.U32("chunk_count");
  if (*index_pos == 0)
    throw DataError(p + ": the bag has no index (index_pos 0: recording was not closed); `rosbag reindex` rebuilds it");
  if (*index_pos < h.end() || *index_pos >= file_.size())
    throw DataError(fmt::format("{}: the index position {} lies outside the file ({} bytes): the bag is truncated "
                                "or its header damaged",
                                p, *index_pos, file_.size()));
}

void BagReader::ReadIndexSection(uint64_t index_pos, uint32_t conn_count, uint32_t chunk_count) {
  const std::string& p = file_.path();
  std::vector<std::pair<BagChunkInfo, std::map<uint32_t, uint32_t>>> infos;  // chunk, counts per connection
  for (uint64_t off = index_pos; off < file_.size();) {
    const BagRecord rec = file_.ReadRecord(off);
    const std::string where = fmt::format("{}: index record at offset {}", p, off);
    const uint8_t op = rec.header.Op();
    if (rec.data_size > kMaxBagHeaderSize)
      throw DataError(fmt::format("{}: {} bytes of data in an index record: damaged bag", where, rec.data_size));
    if (op == static_cast<uint8_t>(BagOp::kConnection)) {
      BagConnection c;
      c.id = rec.header.U32("conn");
      const std::vector<uint8_t> data = file_.ReadBytes(rec.data_offset, rec.data_size);
      const BagHeaderFields ch = BagHeaderFields::Parse(data.data(), data.size(), where + " (connection header)");
      c.topic = rec.header.Str("topic");
      c.type = ch.Str("type");
      c.md5sum = ch.StrOr("md5sum", "");
      c.message_definition = ch.StrOr("message_definition", "");
      if (Connection(c.id)) throw DataError(fmt::format("{}: connection {} defined twice", where, c.id));
      connections_.push_back(std::move(c));
    } else if (op == static_cast<uint8_t>(BagOp::kChunkInfo)) {
      if (rec.header.U32("ver") != 1)
        throw DataError(fmt::format("{}: chunk info version {} (only 1 is defined)", where, rec.header.U32("ver")));
      BagChunkInfo ci;
      ci.position = rec.header.U64("chunk_pos");
      ci.start_time = rec.header.Time("start_time");
      ci.end_time = rec.header.Time("end_time");
      const uint32_t n = rec.header.U32("count");
      if (rec.data_size != 8ull * n)
        throw DataError(fmt::format("{}: chunk info lists {} connections in {} bytes (expected {})", where, n,
                                    rec.data_size, 8ull * n));
      const std::vector<uint8_t> data = file_.ReadBytes(rec.data_offset, rec.data_size);
      ByteReader r(data.data(), data.size(), where);
      std::map<uint32_t, uint32_t> counts;
      for (uint32_t i = 0; i < n; ++i) {
        const uint32_t conn = r.U32();
        counts[conn] = r.U32();
      }
      infos.emplace_back(ci, std::move(counts));
    } else {
      throw DataError(fmt::format("{}: unexpected op 0x{:02x} ({}) in the index section", where, op, BagOpName(op)));
    }
    off = rec.end();
  }
  if (connections_.size() != conn_count || infos.size() != chunk_count)
    throw DataError(fmt::format("{}: the bag header announces {} connections and {} chunks, the index holds {} and {}",
                                p, conn_count, chunk_count, connections_.size(), infos.size()));
  for (size_t i = 0; i < infos.size(); ++i) {
    uint64_t messages = 0;
    for (const auto& [conn, count] : infos[i].second) {
      if (!Connection(conn))
        throw DataError(fmt::format("{}: chunk info of chunk {} names unknown connection {}", p, i, conn));
      messages += count;
    }
    chunks_.push_back(infos[i].first);
    ReadChunkIndex(i, static_cast<uint32_t>(infos[i].second.size()), messages);
  }
}

void BagReader::ReadChunkIndex(size_t chunk, uint32_t connections_in_chunk, uint64_t messages_in_chunk) {
  BagChunkInfo& ci = chunks_[chunk];
  const std::string where = fmt::format("{}: chunk {} at offset {}", file_.path(), chunk, ci.position);
  if (ci.position >= file_.size()) throw DataError(where + ": the chunk position lies past the end of the file");
  const BagRecord rec = file_.ReadRecord(ci.position);
  ExpectOp(rec, BagOp::kChunk, where);
  ci.compression = rec.header.Str("compression");
  ci.uncompressed_size = rec.header.U32("size");
  ci.data_offset = rec.data_offset;
  ci.data_size = rec.data_size;
  uint64_t off = rec.end(), found = 0;
  try {
    for (uint32_t k = 0; k < connections_in_chunk; ++k) {
      const BagRecord ix = file_.ReadRecord(off);
      const std::string iw = fmt::format("{}: index data record at offset {}", where, off);
      ExpectOp(ix, BagOp::kIndexData, iw);
      if (ix.header.U32("ver") != 1)
        throw DataError(fmt::format("{}: index data version {} (only 1 is defined)", iw, ix.header.U32("ver")));
      const uint32_t conn = ix.header.U32("conn"), count = ix.header.U32("count");
      if (!Connection(conn)) throw DataError(fmt::format("{}: unknown connection {}", iw, conn));
      if (ix.data_size != 12ull * count)
        throw DataError(fmt::format("{}: {} entries in {} bytes (expected {})", iw, count, ix.data_size, 12ull * count));
      const std::vector<uint8_t> data = file_.ReadBytes(ix.data_offset, ix.data_size);
      ByteReader r(data.data(), data.size(), iw);
      for (uint32_t e = 0; e < count; ++e) {
        BagMessageRef m;
        m.time = BagTimeToNs(r.U64());
        m.offset = r.U32();
        m.connection = conn;
        m.chunk = static_cast<uint32_t>(chunk);
        if (m.offset >= ci.uncompressed_size)
          throw DataError(fmt::format("{}: message offset {} lies outside the chunk ({} bytes uncompressed)", iw,
                                      m.offset, ci.uncompressed_size));
        index_.push_back(m);
      }
      found += count;
      off = ix.end();
    }
  } catch (const DataError& e) {
    throw DataError(where + ": its index data records are unreadable (wrong chunk size or damaged index): " + e.what());
  }
  if (found != messages_in_chunk)
    throw DataError(fmt::format("{}: the chunk info counts {} messages, its index data records {}", where,
                                messages_in_chunk, found));
}

const std::vector<uint8_t>& BagReader::ChunkData(uint32_t chunk) {
  for (auto it = cache_.begin(); it != cache_.end(); ++it)
    if (it->chunk == chunk) {
      cache_.splice(cache_.begin(), cache_, it);
      return cache_.front().data;
    }
  const BagChunkInfo& ci = chunks_.at(chunk);
  const std::string where = fmt::format("{}: chunk {} at offset {} ({})", file_.path(), chunk, ci.position,
                                        ci.compression);
  std::vector<uint8_t> data = DecompressChunk(ci.compression, file_.ReadBytes(ci.data_offset, ci.data_size),
                                              ci.uncompressed_size, where);
  ++chunks_decompressed_;
  if (cache_.size() >= kCachedChunks) cache_.pop_back();
  cache_.push_front({chunk, std::move(data)});
  return cache_.front().data;
}

bool BagReader::Read(const BagMessageRef& ref, BagMessage* out, std::string* error) {
  if (auto bad = bad_chunks_.find(ref.chunk); bad != bad_chunks_.end()) {
    *error = bad->second;
    return false;
  }
  const std::vector<uint8_t>* chunk = nullptr;
  try {
    chunk = &ChunkData(ref.chunk);
  } catch (const DataError& e) {
    bad_chunks_[ref.chunk] = *error = e.what();
    return false;
  }
  const std::vector<uint8_t>& buf = *chunk;
  try {
    const std::string where = fmt::format("{}: chunk {}", file_.path(), ref.chunk);
    const BagRecord rec = ParseRecordInBuffer(buf, ref.offset, where);
    ExpectOp(rec, BagOp::kMessageData, fmt::format("{}, chunk offset {}", where, ref.offset));
    if (rec.header.U32("conn") != ref.connection)
      throw DataError(fmt::format("{}, chunk offset {}: message of connection {}, the index says {}", where,
                                  ref.offset, rec.header.U32("conn"), ref.connection));
    out->time = rec.header.Time("time");
    out->connection = Connection(ref.connection);
    out->data.assign(buf.begin() + static_cast<std::ptrdiff_t>(rec.data_offset),
                     buf.begin() + static_cast<std::ptrdiff_t>(rec.end()));
    return true;
  } catch (const DataError& e) {
    *error = e.what();
    return false;
  }
}

}  // namespace dkvins::io
