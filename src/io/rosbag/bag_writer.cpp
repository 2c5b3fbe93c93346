#include "io/rosbag/bag_writer.h"

#include <cstring>

#include "core/error.h"
#include "core/log.h"
#include "io/rosbag/bag_records.h"
#include "io/rosbag/ros_messages.h"

namespace dkvins::io {
namespace {

constexpr char kMagic[] = "#ROSBAG V2.0\n";
constexpr size_t kMagicSize = sizeof(kMagic) - 1;
constexpr uint32_t kBagHeaderRecordSize = 4096;  // rosbag pads the bag header record to this

void PutU32(std::vector<uint8_t>* b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b->push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void PutU64(std::vector<uint8_t>* b, uint64_t v) {
  for (int i = 0; i < 8; ++i) b->push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void PutF64(std::vector<uint8_t>* b, double v) {
  uint64_t u;
  std::memcpy(&u, &v, sizeof(u));
  PutU64(b, u);
}
void PutBytes(std::vector<uint8_t>* b, const void* p, size_t n) {
  const auto* c = static_cast<const uint8_t*>(p);
  b->insert(b->end(), c, c + n);
}
void PutString(std::vector<uint8_t>* b, const std::string& s) {  // ROS serialization: length + bytes
  PutU32(b, static_cast<uint32_t>(s.size()));
  PutBytes(b, s.data(), s.size());
}
// A bag time: uint32 seconds, uint32 nanoseconds.
uint64_t BagTime(Timestamp t) {
  if (t < 0) throw Error("bag writer: negative time " + std::to_string(t) + " ns");
  const auto sec = static_cast<uint64_t>(t / 1000000000), nsec = static_cast<uint64_t>(t % 1000000000);
  if (sec > 0xffffffffu) throw Error("bag writer: time " + std::to_string(t) + " ns is past the bag format's range");
  return sec | (nsec << 32);
}

// Header fields "name=value", each prefixed by its length.
class Fields {
 public:
  Fields& Raw(const std::string& name, const void* p, size_t n) {
    PutU32(&b_, static_cast<uint32_t>(name.size() + 1 + n));
    PutBytes(&b_, name.data(), name.size());
    b_.push_back('=');
    PutBytes(&b_, p, n);
    return *this;
  }
  Fields& Op(BagOp op) {
    const auto v = static_cast<uint8_t>(op);
    return Raw("op", &v, 1);
  }
  Fields& U32(const std::string& name, uint32_t v) {
    std::vector<uint8_t> t;
    PutU32(&t, v);
    return Raw(name, t.data(), t.size());
  }
  Fields& U64(const std::string& name, uint64_t v) {
    std::vector<uint8_t> t;
    PutU64(&t, v);
    return Raw(name, t.data(), t.size());
  }
  Fields& Str(const std::string& name, const std::string& v) { return Raw(name, v.data(), v.size()); }
  const std::vector<uint8_t>& bytes() const { return b_; }

 private:
  std::vector<uint8_t> b_;
};

// A record: header length, header, data length, data.
void PutRecord(std::vector<uint8_t>* b, const Fields& header, const void* data, size_t n) {
  PutU32(b, static_cast<uint32_t>(header.bytes().size()));
  PutBytes(b, header.bytes().data(), header.bytes().size());
  PutU32(b, static_cast<uint32_t>(n));
  PutBytes(b, data, n);
}

void PutHeader(std::vector<uint8_t>* b, uint32_t seq, Timestamp t, const std::string& frame_id) {  // std_msgs/Header
  PutU32(b, seq);
  PutU64(b, BagTime(t));
  PutString(b, frame_id);
}

}  // namespace

BagWriter::BagWriter(const std::string& path, uint32_t chunk_bytes)
    : path_(path), out_(path, std::ios::binary | std::ios::trunc), chunk_bytes_(chunk_bytes) {
  if (!out_) throw Error("bag writer: cannot create " + path);
  out_.write(kMagic, kMagicSize);
  const std::vector<uint8_t> placeholder(kBagHeaderRecordSize, ' ');  // the header goes here at Close
  out_.write(reinterpret_cast<const char*>(placeholder.data()), placeholder.size());
}

BagWriter::~BagWriter() {
  if (closed_) return;
  try {
    Close();
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
  }
}

uint32_t BagWriter::AddConnection(const std::string& topic, const std::string& type, const std::string& md5,
                                  const std::string& definition) {
  connections_.push_back({topic, type, md5, definition});
  declared_.push_back(false);
  return static_cast<uint32_t>(connections_.size() - 1);
}

namespace {
// A connection record: conn and topic in the header; topic, type, md5sum, message_definition in its data.
void PutConnection(std::vector<uint8_t>* b, uint32_t conn, const std::string& topic, const std::string& type,
                   const std::string& md5, const std::string& definition) {
  Fields data;
  data.Str("topic", topic).Str("type", type).Str("md5sum", md5).Str("message_definition", definition);
  Fields header;
  header.Op(BagOp::kConnection).U32("conn", conn).Str("topic", topic);
  PutRecord(b, header, data.bytes().data(), data.bytes().size());
}
}  // namespace

void BagWriter::Write(uint32_t conn, Timestamp t, const std::vector<uint8_t>& data) {
  if (closed_) throw Error("bag writer: " + path_ + " is closed");
  if (conn >= connections_.size()) throw Error("bag writer: unknown connection " + std::to_string(conn));
  const uint64_t time = BagTime(t);  // checked before anything of the message is recorded
  if (!declared_[conn]) {  // a connection record precedes its first message in each chunk
    const Connection& c = connections_[conn];
    PutConnection(&chunk_, conn, c.topic, c.type, c.md5, c.definition);
    declared_[conn] = true;
  }
  if (open_.counts.empty()) open_.start = open_.end = t;
  open_.start = std::min(open_.start, t);
  open_.end = std::max(open_.end, t);
  ++open_.counts[conn];
  chunk_index_[conn].emplace_back(t, static_cast<uint32_t>(chunk_.size()));
  Fields header;
  header.Op(BagOp::kMessageData).U32("conn", conn).U64("time", time);
  PutRecord(&chunk_, header, data.data(), data.size());
  if (chunk_.size() >= chunk_bytes_) FlushChunk();
}

void BagWriter::FlushChunk() {
  if (open_.counts.empty()) return;
  open_.position = static_cast<uint64_t>(out_.tellp());
  std::vector<uint8_t> b;
  Fields header;
  header.Op(BagOp::kChunk).Str("compression", "none").U32("size", static_cast<uint32_t>(chunk_.size()));
  PutRecord(&b, header, chunk_.data(), chunk_.size());
  for (const auto& [conn, entries] : chunk_index_) {
    std::vector<uint8_t> data;
    for (const auto& [t, offset] : entries) {
      PutU64(&data, BagTime(t));
      PutU32(&data, offset);
    }
    Fields ih;
    ih.Op(BagOp::kIndexData).U32("ver", 1).U32("conn", conn).U32("count", static_cast<uint32_t>(entries.size()));
    PutRecord(&b, ih, data.data(), data.size());
  }
  out_.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  if (!out_) throw Error("bag writer: write failed in " + path_);
  chunks_.push_back(open_);
  open_ = ChunkInfo{};
  chunk_.clear();
  chunk_index_.clear();
  std::fill(declared_.begin(), declared_.end(), false);
}

void BagWriter::Close() {
  if (closed_) return;
  closed_ = true;
  FlushChunk();
  const auto index_pos = static_cast<uint64_t>(out_.tellp());
  std::vector<uint8_t> b;
  for (size_t c = 0; c < connections_.size(); ++c) {
    const Connection& k = connections_[c];
    PutConnection(&b, static_cast<uint32_t>(c), k.topic, k.type, k.md5, k.definition);
  }
  for (const ChunkInfo& ci : chunks_) {
    std::vector<uint8_t> data;
    for (const auto& [conn, count] : ci.counts) {
      PutU32(&data, conn);
      PutU32(&data, count);
    }
    Fields h;
    h.Op(BagOp::kChunkInfo).U32("ver", 1).U64("chunk_pos", ci.position).U64("start_time", BagTime(ci.start));
    h.U64("end_time", BagTime(ci.end)).U32("count", static_cast<uint32_t>(ci.counts.size()));
    PutRecord(&b, h, data.data(), data.size());
  }
  out_.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  // The bag header record, padded with spaces to its 4096 bytes.
  Fields h;
  h.Op(BagOp::kBagHeader).U64("index_pos", index_pos).U32("conn_count", static_cast<uint32_t>(connections_.size()));
  h.U32("chunk_count", static_cast<uint32_t>(chunks_.size()));
  const size_t padding = kBagHeaderRecordSize - 8 - h.bytes().size();
  std::vector<uint8_t> rec;
  PutRecord(&rec, h, std::string(padding, ' ').data(), padding);
  out_.seekp(static_cast<std::streamoff>(kMagicSize));
  out_.write(reinterpret_cast<const char*>(rec.data()), static_cast<std::streamsize>(rec.size()));
  out_.close();
  if (!out_) throw Error("bag writer: write failed in " + path_);
}

std::vector<uint8_t> SerializeRosMono8Image(Timestamp t, const std::string& frame_id, uint32_t seq, const cv::Mat& grey) {
  if (grey.empty() || grey.type() != CV_8UC1) throw Error("bag writer: a mono8 image must be a non-empty 8-bit grey image");
  std::vector<uint8_t> b;
  PutHeader(&b, seq, t, frame_id);
  PutU32(&b, static_cast<uint32_t>(grey.rows));
  PutU32(&b, static_cast<uint32_t>(grey.cols));
  PutString(&b, "mono8");
  b.push_back(0);  // is_bigendian
  PutU32(&b, static_cast<uint32_t>(grey.cols));  // step
  PutU32(&b, static_cast<uint32_t>(grey.rows * grey.cols));
  for (int r = 0; r < grey.rows; ++r) PutBytes(&b, grey.ptr<uint8_t>(r), static_cast<size_t>(grey.cols));
  return b;
}

std::vector<uint8_t> SerializeRosImu(const ImuSample& s, const std::string& frame_id, uint32_t seq) {
  std::vector<uint8_t> b;
  PutHeader(&b, seq, s.t, frame_id);
  for (int i = 0; i < 3; ++i) PutF64(&b, 0.0);
  PutF64(&b, 1.0);  // orientation (x, y, z, w): unknown, see its covariance
  for (int i = 0; i < 9; ++i) PutF64(&b, i == 0 ? -1.0 : 0.0);
  for (int i = 0; i < 3; ++i) PutF64(&b, s.gyro[i]);
  for (int i = 0; i < 9; ++i) PutF64(&b, 0.0);
  for (int i = 0; i < 3; ++i) PutF64(&b, s.accel[i]);
  for (int i = 0; i < 9; ++i) PutF64(&b, 0.0);
  return b;
}

const std::string& RosMessageDefinition(const std::string& type) {
  static const std::string kHeader =
      "\n================================================================================\n"
      "MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n";
  static const std::string kImage =
      "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\n"
      "uint8[] data\n" + kHeader;
  static const std::string kImu =
      "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\n"
      "geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n"
      "geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n" + kHeader +
      "================================================================================\n"
      "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"
      "================================================================================\n"
      "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";
  static const std::string kNone;
  if (type == kRosImageType) return kImage;
  if (type == kRosImuType) return kImu;
  return kNone;
}

}  // namespace dkvins::io
