// Decoders of the ROS messages dkvins reads from bags, from their serialized form (ROS 1
// serialization: little-endian, strings and arrays prefixed by a uint32 length):
//   std_msgs/Header          uint32 seq, time stamp, string frame_id
//   sensor_msgs/Image        Header, uint32 height, width, string encoding, uint8 is_bigendian,
//                            uint32 step, uint8[] data  (encodings mono8, bgr8, rgb8, bgra8, rgba8)
//   sensor_msgs/CompressedImage  Header, string format, uint8[] data (PNG/JPEG: cv::imdecode)
//   sensor_msgs/Imu          Header, Quaternion orientation, float64[9] covariance,
//                            Vector3 angular_velocity, float64[9], Vector3 linear_acceleration, float64[9]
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

// The MD5 sums ROS computes for these definitions; a connection with another sum carries a
// different definition under the same name and is refused.
std::string RosMd5ForType(const std::string& type);  // "" for types dkvins does not decode

struct RosImage {
  Timestamp stamp = 0;  // header stamp (sensor time)
  cv::Mat grey;         // 8-bit, one channel
};

// Either image type, chosen by `type` (a connection's type); colour is converted to grey.
RosImage DecodeRosImage(const std::string& type, const std::vector<uint8_t>& data, const std::string& where);
// The sample's header stamp, angular velocity [rad/s] and linear acceleration [m/s^2].
ImuSample DecodeRosImu(const std::vector<uint8_t>& data, const std::string& where);

}  // namespace dkvins::io
