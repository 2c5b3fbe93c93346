// What the bag frame source (pipeline/bag_frame_source.h) needs of a recording: topics with
// their types, an index of messages in time order, and reading one message. Implemented by the
// ROS 1 bag reader (io/rosbag/bag_reader.h) and the rosbag2 sqlite3 reader
// (io/rosbag2/sqlite_bag.h); OpenMessageBag picks one from what the path holds.
#pragma once
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "io/rosbag/bag_records.h"

namespace dkvins::io {

struct BagConnection {
  uint32_t id = 0;
  std::string topic, type, md5sum, message_definition;  // rosbag2: no md5sum / definition
};

// One message in the index: record time, connection, and where it is (ROS 1: chunk (index into
// chunks()) and offset of its message data record in the decompressed chunk; rosbag2: offset is
// the message's position in the reader's row list).
struct BagMessageRef {
  Timestamp time = 0;
  uint32_t connection = 0;
  uint32_t chunk = 0;
  uint32_t offset = 0;
};

struct BagMessage {
  Timestamp time = 0;  // record (receive) time; the sensor stamp is in the message header
  const BagConnection* connection = nullptr;
  std::vector<uint8_t> data;  // the serialized message (ROS 1 serialization, or CDR for rosbag2)
};

struct BagTopicInfo {
  std::string topic, type;
  uint64_t count = 0;
  Timestamp first = 0, last = 0;  // record times
  double RateHz() const;          // (count - 1) / (last - first); 0 for fewer than two messages
};

class MessageBag {
 public:
  virtual ~MessageBag() = default;
  virtual const std::string& path() const = 0;
  virtual uint64_t file_size() const = 0;
  virtual const std::vector<BagConnection>& connections() const = 0;
  virtual const std::vector<BagMessageRef>& index() const = 0;  // sorted by time
  const BagConnection* Connection(uint32_t id) const;           // null when unknown
  std::vector<BagTopicInfo> Topics() const;                     // sorted by topic name
  // The index entries of the messages on `topics`, in time order (ties: file order).
  std::vector<BagMessageRef> Select(const std::set<std::string>& topics) const;
  // Reads one message; false with *error set when it cannot be read (damaged chunk or database).
  virtual bool Read(const BagMessageRef& ref, BagMessage* out, std::string* error) = 0;
  virtual int chunks_decompressed() const { return 0; }
};

// True for a ROS 1 bag (io/rosbag/bag_reader.h: IsRosbagPath) or a rosbag2 sqlite3 bag
// (io/rosbag2/sqlite_bag.h: IsRosbag2Path).
bool IsMessageBagPath(const std::string& path);
// The reader for the path; DataError naming it when damaged or missing.
std::unique_ptr<MessageBag> OpenMessageBag(const std::string& path);

}  // namespace dkvins::io
