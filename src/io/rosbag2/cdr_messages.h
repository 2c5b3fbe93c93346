// Decoders of the ROS 2 messages dkvins reads from rosbag2, CDR-serialized (io/rosbag2/cdr_reader.h):
//   std_msgs/msg/Header      builtin_interfaces/Time stamp (int32 sec, uint32 nanosec), string frame_id
//   sensor_msgs/msg/Image    Header, uint32 height, uint32 width, string encoding, uint8 is_bigendian,
//                            uint32 step, sequence<uint8> data
//   sensor_msgs/msg/CompressedImage  Header, string format, sequence<uint8> data
//   sensor_msgs/msg/Imu      Header, Quaternion orientation (4 float64), float64[9] covariance,
//                            Vector3 angular_velocity, float64[9], Vector3 linear_acceleration, float64[9]
// The image payloads go through the same conversion as ROS 1's (io/rosbag/ros_messages.h).
// Damage throws DataError "<where>: ...".
#pragma once
#include <string>
#include <vector>

#include "io/rosbag/ros_messages.h"

namespace dkvins::io {

RosImage DecodeCdrImage(const std::string& type, const std::vector<uint8_t>& data, const std::string& where);
ImuSample DecodeCdrImu(const std::vector<uint8_t>& data, const std::string& where);

}  // namespace dkvins::io
