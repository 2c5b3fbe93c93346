#include "io/rosbag2/cdr_messages.h"

#include <fmt/format.h>

#include "core/error.h"
#include "io/rosbag2/cdr_reader.h"

namespace dkvins::io {
namespace {

Timestamp ReadStamp(CdrReader* r) {
  const int32_t sec = r->I32();
  const uint32_t nanosec = r->U32();
  if (nanosec >= 1'000'000'000u) throw DataError(fmt::format("{}: header stamp nanosec {} >= 1e9", r->where(), nanosec));
  r->String("header.frame_id");
  return static_cast<Timestamp>(sec) * 1'000'000'000 + static_cast<Timestamp>(nanosec);
}

}  // namespace

RosImage DecodeCdrImage(const std::string& type, const std::vector<uint8_t>& data, const std::string& where) {
  CdrReader r(data.data(), data.size(), where);
  RosImage img;
  img.stamp = ReadStamp(&r);
  uint32_t size = 0;
  if (type == kRos2ImageType) {
    const uint32_t height = r.U32(), width = r.U32();
    const std::string encoding = r.String("encoding");
    r.U8();  // is_bigendian: irrelevant for 8-bit encodings
    const uint32_t step = r.U32();
    const uint8_t* pixels = r.Bytes("image data", &size);
    img.grey = RawImageToGrey(height, width, encoding, step, pixels, size, where);
  } else if (type == kRos2CompressedImageType) {
    const std::string format = r.String("format");
    const uint8_t* bytes = r.Bytes("compressed image data", &size);
    img.grey = CompressedImageToGrey(format, bytes, size, where);
  } else {
    throw DataError(where + ": type " + type + " is not an image (sensor_msgs/msg/Image or CompressedImage)");
  }
  return img;
}

ImuSample DecodeCdrImu(const std::vector<uint8_t>& data, const std::string& where) {
  CdrReader r(data.data(), data.size(), where);
  ImuSample s;
  s.t = ReadStamp(&r);
  r.SkipF64(4 + 9, "orientation and its covariance");
  for (int i = 0; i < 3; ++i) s.gyro[i] = r.F64();
  r.SkipF64(9, "angular velocity covariance");
  for (int i = 0; i < 3; ++i) s.accel[i] = r.F64();
  r.SkipF64(9, "linear acceleration covariance");
  return s;
}

}  // namespace dkvins::io
