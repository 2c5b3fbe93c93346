// ROS bag reader (io/rosbag) and message decoders on arbitrary bytes as a .bag file: opening
// either succeeds with a consistent index or throws DataError; every indexed message is then read
// (or reported unreadable) and decoded (or rejected with DataError). Nothing else may escape.
#include <cstddef>
#include <cstdint>

#include "core/error.h"
#include "fuzz_files.h"
#include "io/rosbag/bag_reader.h"
#include "io/rosbag/ros_messages.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  using namespace dkvins;
  static const std::string path = fuzz::ScratchPath("input.bag");
  fuzz::WriteFile(path, data, size);
  try {
    auto bag = io::BagReader::Open(path);
    const auto& index = bag->index();
    for (size_t i = 1; i < index.size(); ++i)
      if (index[i].time < index[i - 1].time) __builtin_trap();  // documented: sorted by time
    (void)bag->Topics();
    for (const auto& ref : index) {
      if (ref.chunk >= bag->chunks().size() || !bag->Connection(ref.connection)) __builtin_trap();
      io::BagMessage m;
      std::string error;
      if (!bag->Read(ref, &m, &error)) {
        if (error.empty()) __builtin_trap();
        continue;
      }
      try {
        if (m.connection->type == io::kRosImuType) {
          (void)io::DecodeRosImu(m.data, "fuzz");
        } else {
          const io::RosImage img = io::DecodeRosImage(m.connection->type, m.data, "fuzz");
          if (img.grey.empty() || img.grey.type() != CV_8UC1) __builtin_trap();
        }
      } catch (const DataError&) {
      }
    }
  } catch (const DataError&) {
  }
  return 0;
}
