#include "io/rosbag/ros_messages.h"

#include <fmt/format.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "io/png_grey.h"
#include "io/rosbag/bag_records.h"
#include "io/rosbag/byte_reader.h"
#include "io/rosbag2/cdr_messages.h"

namespace dkvins::io {

namespace {
constexpr uint32_t kMaxImageSide = 1u << 15;

Timestamp ReadHeaderStamp(ByteReader* r) {
  r->U32();  // seq
  const Timestamp stamp = BagTimeToNs(r->U64());
  r->String("header.frame_id");
  return stamp;
}

// cv::cvtColor code to grey for an 8-bit colour encoding; -1 for mono8, -2 when unsupported.
int GreyConversion(const std::string& encoding, int* channels) {
  *channels = 1;
  if (encoding == "mono8" || encoding == "8UC1") return -1;
  *channels = 3;
  if (encoding == "bgr8" || encoding == "8UC3") return cv::COLOR_BGR2GRAY;
  if (encoding == "rgb8") return cv::COLOR_RGB2GRAY;
  *channels = 4;
  if (encoding == "bgra8" || encoding == "8UC4") return cv::COLOR_BGRA2GRAY;
  if (encoding == "rgba8") return cv::COLOR_RGBA2GRAY;
  return -2;
}

cv::Mat DecodeRawImage(ByteReader* r) {
  const uint32_t height = r->U32(), width = r->U32();
  const std::string encoding = r->String("encoding");
  r->U8();  // is_bigendian: irrelevant for 8-bit encodings
  const uint32_t step = r->U32();
  uint32_t size = 0;
  const uint8_t* pixels = r->Block("image data", &size);
  return RawImageToGrey(height, width, encoding, step, pixels, size, r->where());
}

cv::Mat DecodeCompressedImage(ByteReader* r) {
  const std::string format = r->String("format");
  uint32_t size = 0;
  const uint8_t* bytes = r->Block("compressed image data", &size);
  return CompressedImageToGrey(format, bytes, size, r->where());
}
}  // namespace

cv::Mat RawImageToGrey(uint32_t height, uint32_t width, const std::string& encoding, uint32_t step,
                       const uint8_t* pixels, size_t size, const std::string& where) {
  int channels = 0;
  const int conversion = GreyConversion(encoding, &channels);
  if (conversion == -2)
    throw DataError(where + ": image encoding '" + encoding +
                    "' is not supported (mono8, bgr8, rgb8, bgra8, rgba8; 16-bit and Bayer images are not)");
  if (width == 0 || height == 0 || width > kMaxImageSide || height > kMaxImageSide)
    throw DataError(fmt::format("{}: implausible image size {}x{}", where, width, height));
  if (step < static_cast<uint64_t>(width) * channels)
    throw DataError(fmt::format("{}: row step {} is shorter than {} pixels of {} ({} bytes)", where, step, width,
                                encoding, static_cast<uint64_t>(width) * channels));
  if (static_cast<uint64_t>(step) * height > size)
    throw DataError(fmt::format("{}: {}x{} {} image with step {} needs {} bytes, the message holds {}", where,
                                width, height, encoding, step, static_cast<uint64_t>(step) * height, size));
  const cv::Mat view(static_cast<int>(height), static_cast<int>(width), CV_8UC(channels), const_cast<uint8_t*>(pixels),
                     step);
  cv::Mat grey;
  if (conversion == -1)
    grey = view.clone();
  else
    cv::cvtColor(view, grey, conversion);
  return grey;
}

cv::Mat CompressedImageToGrey(const std::string& format, const uint8_t* bytes, size_t size, const std::string& where) {
  cv::Mat grey;
  std::string png_error;  // OpenCV decides on anything the fast path does not decode
  if (DecodePngGrey(bytes, size, &grey, &png_error) == PngGreyStatus::kDecoded) return grey;
  try {
    grey = cv::imdecode(cv::Mat(1, static_cast<int>(size), CV_8U, const_cast<uint8_t*>(bytes)), cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    throw DataError(where + ": cannot decode the '" + format + "' image: " + e.what());
  }
  if (grey.empty()) throw DataError(where + ": cannot decode the '" + format + "' image (corrupt or unknown format)");
  return grey;
}

bool IsImageMessageType(const std::string& type) {
  return type == kRosImageType || type == kRosCompressedImageType || type == kRos2ImageType ||
         type == kRos2CompressedImageType;
}

bool IsImuMessageType(const std::string& type) { return type == kRosImuType || type == kRos2ImuType; }

ImuSample DecodeImuMessage(const std::string& type, const std::vector<uint8_t>& data, const std::string& where) {
  if (type == kRos2ImuType) return DecodeCdrImu(data, where);
  if (type != kRosImuType) throw DataError(where + ": type " + type + " is not an IMU message (sensor_msgs/Imu)");
  return DecodeRosImu(data, where);
}

std::string RosMd5ForType(const std::string& type) {
  if (type == kRosImageType) return "060021388200f6f0f447d0fcd9c64743";
  if (type == kRosCompressedImageType) return "8f7a12909da2c9d3332d540a0977563f";
  if (type == kRosImuType) return "6a62c6daae103f4ff57a132d6f95cec2";
  return "";
}

RosImage DecodeRosImage(const std::string& type, const std::vector<uint8_t>& data, const std::string& where) {
  if (type == kRos2ImageType || type == kRos2CompressedImageType) return DecodeCdrImage(type, data, where);
  ByteReader r(data.data(), data.size(), where);
  RosImage img;
  img.stamp = ReadHeaderStamp(&r);
  if (type == kRosImageType)
    img.grey = DecodeRawImage(&r);
  else if (type == kRosCompressedImageType)
    img.grey = DecodeCompressedImage(&r);
  else
    throw DataError(where + ": type " + type + " is not an image (sensor_msgs/Image or sensor_msgs/CompressedImage)");
  return img;
}

ImuSample DecodeRosImu(const std::vector<uint8_t>& data, const std::string& where) {
  ByteReader r(data.data(), data.size(), where);
  ImuSample s;
  s.t = ReadHeaderStamp(&r);
  r.Skip(8 * (4 + 9), "orientation and its covariance");
  for (int i = 0; i < 3; ++i) s.gyro[i] = r.F64();
  r.Skip(8 * 9, "angular velocity covariance");
  for (int i = 0; i < 3; ++i) s.accel[i] = r.F64();
  r.Skip(8 * 9, "linear acceleration covariance");
  return s;
}

}  // namespace dkvins::io
