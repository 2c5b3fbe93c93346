// Writer of ROS bag 2.0 files (no ROS needed), the layout io/rosbag/bag_records.h describes and
// BagReader reads: the "#ROSBAG V2.0" line, a bag header record padded to 4096 bytes (rewritten
// at Close with the index position and counts), uncompressed chunks of connection and message
// records each followed by one index data record per connection in it, then the connection
// records and one chunk info record per chunk. Messages stream to the file: memory is one chunk.
// Also the serialization of the messages dkvins reads (ros_messages.h): sensor_msgs/Image
// (mono8) and sensor_msgs/Imu, with the ROS message definitions in their connection headers so
// that other tools (python3-rosbag, rqt_bag) can decode them too.
#pragma once
#include <cstdint>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/measurements.h"
#include "core/time.h"

namespace dkvins::io {

class BagWriter {
 public:
  // Creates (truncates) path; Error when it cannot be opened. chunk_bytes: a chunk is closed
  // once its messages reach this size (rosbag's default is 768 KiB).
  explicit BagWriter(const std::string& path, uint32_t chunk_bytes = 768u * 1024u);
  ~BagWriter();  // Close() if not closed (errors there are logged, not thrown)
  BagWriter(const BagWriter&) = delete;
  BagWriter& operator=(const BagWriter&) = delete;

  // A topic with its message type, MD5 sum and definition; returns its connection id.
  uint32_t AddConnection(const std::string& topic, const std::string& type, const std::string& md5,
                         const std::string& definition);
  // One message on connection conn at receive time t (ns, >= 0); data is the serialized message.
  void Write(uint32_t conn, Timestamp t, const std::vector<uint8_t>& data);
  // Writes the last chunk, the index section and the final bag header. Error on a write error.
  void Close();

 private:
  void FlushChunk();

  struct Connection {
    std::string topic, type, md5, definition;
  };
  struct ChunkInfo {
    uint64_t position = 0;
    Timestamp start = 0, end = 0;
    std::map<uint32_t, uint32_t> counts;  // conn -> messages in the chunk
  };

  std::string path_;
  std::ofstream out_;
  uint32_t chunk_bytes_;
  bool closed_ = false;
  std::vector<Connection> connections_;
  std::vector<ChunkInfo> chunks_;
  // The open chunk: its records, the connections it has declared, its index entries.
  std::vector<uint8_t> chunk_;
  std::vector<bool> declared_;
  std::map<uint32_t, std::vector<std::pair<Timestamp, uint32_t>>> chunk_index_;  // conn -> (time, offset)
  ChunkInfo open_;
};

// ROS 1 serialization of sensor_msgs/Image (encoding mono8; grey: CV_8UC1) and sensor_msgs/Imu
// (no orientation: covariance[0] = -1 as the message's convention says), stamped t.
std::vector<uint8_t> SerializeRosMono8Image(Timestamp t, const std::string& frame_id, uint32_t seq, const cv::Mat& grey);
std::vector<uint8_t> SerializeRosImu(const ImuSample& s, const std::string& frame_id, uint32_t seq);
// The message definitions as ROS writes them into a connection header (with the nested types).
const std::string& RosMessageDefinition(const std::string& type);  // "" for other types

}  // namespace dkvins::io
