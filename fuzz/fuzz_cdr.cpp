// CDR decoders of the rosbag2 messages (io/rosbag2/cdr_messages.h) on arbitrary bytes: the first
// byte picks the type (Image, CompressedImage, Imu), the rest is the serialized message. Each
// either decodes (an 8-bit grey image; any IMU sample) or throws DataError; nothing else escapes.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/error.h"
#include "io/rosbag2/cdr_messages.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  using namespace dkvins;
  if (size == 0) return 0;
  const std::vector<uint8_t> msg(data + 1, data + size);
  try {
    switch (data[0] % 3) {
      case 0: {
        const io::RosImage img = io::DecodeCdrImage(io::kRos2ImageType, msg, "fuzz");
        if (img.grey.empty() || img.grey.type() != CV_8UC1) __builtin_trap();
        break;
      }
      case 1: {
        const io::RosImage img = io::DecodeCdrImage(io::kRos2CompressedImageType, msg, "fuzz");
        if (img.grey.empty() || img.grey.type() != CV_8UC1) __builtin_trap();
        break;
      }
      default:
        (void)io::DecodeCdrImu(msg, "fuzz");
    }
  } catch (const DataError&) {
  }
  return 0;
}
