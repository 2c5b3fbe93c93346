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

namespace dkvins::io {

// True for a regular file named *.bag or starting with "#ROSBAG" (whatever its name).
bool IsRosbagPath(const std::string& path);

struct BagConnection {
  uint32_t id = 0;
  std::string topic, type, md5sum, message_definition;
};

struct BagChunkInfo {
  uint64_t position = 0;  // of the chunk record in the file
  Timestamp start_time = 0, end_time = 0;
  std::string compression;
  uint32_t uncompressed_size = 0;
  uint64_t data_offset = 0;
  uint32_t data_size = 0;
};

// One message in the index: record time, connection, chunk (index into chunks()), offset of its
// message data record inside the decompressed chunk.
struct BagMessageRef {
  Timestamp time = 0;
  uint32_t connection = 0;
  uint32_t chunk = 0;
  uint32_t offset = 0;
};

struct BagMessage {
  Timestamp time = 0;  // record (receive) time; the sensor stamp is in the message header
  const BagConnection* connection = nullptr;
  std::vector<uint8_t> data;  // the ROS-serialized message
};

struct BagTopicInfo {
  std::string topic, type;
  uint64_t count = 0;
  Timestamp first = 0, last = 0;  // record times
  double RateHz() const;          // (count - 1) / (last - first); 0 for fewer than two messages
};

class BagReader {
 public:
  static std::unique_ptr<BagReader> Open(const std::string& path);  // DataError on structural damage

  const std::string& path() const { return file_.path(); }
  uint64_t file_size() const { return file_.size(); }
  const std::vector<BagConnection>& connections() const { return connections_; }
  const std::vector<BagChunkInfo>& chunks() const { return chunks_; }
  const std::vector<BagMessageRef>& index() const { return index_; }  // sorted by time
  std::vector<BagTopicInfo> Topics() const;                          // sorted by topic name
  const BagConnection* Connection(uint32_t id) const;                // null when unknown

  // The index entries of the messages on `topics`, in time order (ties: file order).
  std::vector<BagMessageRef> Select(const std::set<std::string>& topics) const;
  // Reads one message. False with *error set when its chunk is damaged (unknown/corrupt
  // compression, wrong sizes, a record that is not the indexed message).
  bool Read(const BagMessageRef& ref, BagMessage* out, std::string* error);
  // How many chunks were decompressed so far (a chunk read twice counts twice).
  int chunks_decompressed() const { return chunks_decompressed_; }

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
