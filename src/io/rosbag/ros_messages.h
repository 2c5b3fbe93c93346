// Decoders of the ROS messages dkvins reads from bags, from their serialized form (ROS 1
// serialization: little-endian, strings and arrays prefixed by a uint32 length):
//   std_msgs/Header          uint32 seq, time stamp, string frame_id
//   sensor_msgs/Image        Header, uint32 height, width, string encoding, uint8 is_bigendian,
//                            uint32 step, uint8[] data  (encodings mono8, bgr8, rgb8, bgra8, rgba8)
//   sensor_msgs/CompressedImage  Header, string format, uint8[] data (PNG/JPEG: cv::imdecode)
//   sensor_msgs/Imu          Header, Quaternion orientation, float64[9] covariance,
//                            Vector3 angular_velocity, float64[9], Vector3 linear_acceleration, float64[9]
// The ROS 2 types of the same names (sensor_msgs/msg/..., CDR-serialized, rosbag2) are decoded by
// io/rosbag2/cdr_messages.h; DecodeRosImage and DecodeImuMessage pick the decoder by type.
// Damage (short data, sizes that disagree, unknown encodings) throws DataError "<where>: ...".
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/measurements.h"
#include "core/time.h"

namespace dkvins::io {

constexpr char kRosImageType[] = "sensor_msgs/Image";
constexpr char kRosCompressedImageType[] = "sensor_msgs/CompressedImage";
constexpr char kRosImuType[] = "sensor_msgs/Imu";
constexpr char kRos2ImageType[] = "sensor_msgs/msg/Image";
constexpr char kRos2CompressedImageType[] = "sensor_msgs/msg/CompressedImage";
constexpr char kRos2ImuType[] = "sensor_msgs/msg/Imu";
bool IsImageMessageType(const std::string& type);  // Image or CompressedImage, ROS 1 or ROS 2
bool IsImuMessageType(const std::string& type);

// The MD5 sums ROS computes for these definitions; a connection with another sum carries a
// different definition under the same name and is refused.
std::string RosMd5ForType(const std::string& type);  // "" for types dkvins does not decode

struct RosImage {
  Timestamp stamp = 0;  // header stamp (sensor time)
  cv::Mat grey;         // 8-bit, one channel
};

// Either image type, ROS 1 or ROS 2, chosen by `type` (a connection's type); colour is converted to grey.
RosImage DecodeRosImage(const std::string& type, const std::vector<uint8_t>& data, const std::string& where);
// The sample's header stamp, angular velocity [rad/s] and linear acceleration [m/s^2] (ROS 1).
ImuSample DecodeRosImu(const std::vector<uint8_t>& data, const std::string& where);
// sensor_msgs/Imu or sensor_msgs/msg/Imu by type.
ImuSample DecodeImuMessage(const std::string& type, const std::vector<uint8_t>& data, const std::string& where);

// The image payloads, whatever the serialization: sensor_msgs/Image's fields (encodings above)
// and sensor_msgs/CompressedImage's (PNG/JPEG), to an 8-bit grey image.
cv::Mat RawImageToGrey(uint32_t height, uint32_t width, const std::string& encoding, uint32_t step,
                       const uint8_t* pixels, size_t size, const std::string& where);
cv::Mat CompressedImageToGrey(const std::string& format, const uint8_t* bytes, size_t size, const std::string& where);

}  // namespace dkvins::io
