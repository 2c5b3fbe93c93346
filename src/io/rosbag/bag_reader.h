// Streaming reader of ROS bag 2.0 files (no ROS needed): opens the bag by its index (bag header
// -> index_pos -> connection and chunk info records -> the index data records after each chunk),
// then reads messages one by one, decompressing one chunk at a time (a few are cached), so the
// memory it needs is the index plus a few chunks whatever the size of the bag.
// Record layout: io/rosbag/bag_records.h. Structural damage found while opening (bad magic,
// missing or truncated index, wrong op codes, sizes running past the file) throws DataError
// naming the file and the offset; a chunk that fails to decompress later is reported by Read().
#pragma once
#include <cstdint>
#include <list>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "core/time.h"
#include "io/rosbag/bag_records.h"
#include "io/rosbag/message_bag.h"

namespace dkvins::io {

// True for a regular file named *.bag or starting with "#ROSBAG" (whatever its name).
bool IsRosbagPath(const std::string& path);

struct BagChunkInfo {
  uint64_t position = 0;  // of the chunk record in the file
  Timestamp start_time = 0, end_time = 0;
  std::string compression;
  uint32_t uncompressed_size = 0;
  uint64_t data_offset = 0;
  uint32_t data_size = 0;
};

class BagReader : public MessageBag {
 public:
  static std::unique_ptr<BagReader> Open(const std::string& path);  // DataError on structural damage

  const std::string& path() const override { return file_.path(); }
  uint64_t file_size() const override { return file_.size(); }
  const std::vector<BagConnection>& connections() const override { return connections_; }
  const std::vector<BagChunkInfo>& chunks() const { return chunks_; }
  const std::vector<BagMessageRef>& index() const override { return index_; }  // sorted by time

  // Reads one message. False with *error set when its chunk is damaged (unknown/corrupt
  // compression, wrong sizes, a record that is not the indexed message).
  bool Read(const BagMessageRef& ref, BagMessage* out, std::string* error) override;
  // How many chunks were decompressed so far (a chunk read twice counts twice).
  int chunks_decompressed() const override { return chunks_decompressed_; }

 private:
  explicit BagReader(const std::string& path) : file_(path) {}
  void ReadBagHeader(uint64_t* index_pos, uint32_t* conn_count, uint32_t* chunk_count);
  void ReadIndexSection(uint64_t index_pos, uint32_t conn_count, uint32_t chunk_count);
  void ReadChunkIndex(size_t chunk, uint32_t connections_in_chunk, uint64_t messages_in_chunk);
  const std::vector<uint8_t>& ChunkData(uint32_t chunk);  // cached; throws DataError

  struct CachedChunk {
    uint32_t chunk;
    std::vector<uint8_t> data;
  };

  BagFile file_;
  std::vector<BagConnection> connections_;
  std::vector<BagChunkInfo> chunks_;
  std::vector<BagMessageRef> index_;
  std::list<CachedChunk> cache_;  // most recently used first
  std::map<uint32_t, std::string> bad_chunks_;  // chunk -> why it cannot be read (tried once)
  int chunks_decompressed_ = 0;
};

}  // namespace dkvins::io
