// Bags for tests, written by Debian's python3-rosbag (tools/euroc_to_rosbag.py) from an EuRoC
// folder, so the reader is checked against bags from the reference implementation; rosbag2
// folders by tools/euroc_to_rosbag2.py (Python's sqlite3, CDR written there from the spec).
#pragma once
#include <filesystem>
#include <string>

namespace dkvins::test {

struct BagWriteResult {
  bool ok = false;
  bool tool_missing = false;  // python3-rosbag absent: skip
  std::string log;            // the tool's output
};

// compression: none | bz2 | lz4; encoding: mono8 | bgr8 | rgb8 | png (CompressedImage).
// An existing file at `bag` is reused (one name per content in a scratch folder).
BagWriteResult WriteEurocBag(const std::filesystem::path& seq, const std::filesystem::path& bag,
                             const std::string& compression, const std::string& encoding = "mono8",
                             const std::string& extra_args = "");

// A rosbag2 folder (sqlite3, CDR) written by tools/euroc_to_rosbag2.py with Python's sqlite3;
// encoding: mono8 | rgb8 (need python3-pil) | png (CompressedImage); extra_args: --big-endian.
BagWriteResult WriteEurocRosbag2(const std::filesystem::path& seq, const std::filesystem::path& dir,
                                 const std::string& encoding = "mono8", const std::string& extra_args = "");

}  // namespace dkvins::test

// Writes the bag or skips the test with a clear message when python3-rosbag is absent.
#define DKVINS_WRITE_BAG_OR_SKIP(seq, bag, ...)                                                   \
  do {                                                                                            \
    const auto dkvins_bag_result = ::dkvins::test::WriteEurocBag(seq, bag, __VA_ARGS__);          \
    if (dkvins_bag_result.tool_missing)                                                           \
      GTEST_SKIP() << "python3-rosbag not installed (apt-get install python3-rosbag python3-roslz4 " \
                      "python3-sensor-msgs): no bag to test with";                                \
    ASSERT_TRUE(dkvins_bag_result.ok) << dkvins_bag_result.log;                                   \
  } while (0)

// Writes the rosbag2 folder or skips the test when /usr/bin/python3 (or PIL for raw images) is absent.
#define DKVINS_WRITE_ROSBAG2_OR_SKIP(seq, dir, ...)                                               \
  do {                                                                                            \
    const auto dkvins_bag2_result = ::dkvins::test::WriteEurocRosbag2(seq, dir, __VA_ARGS__);     \
    if (dkvins_bag2_result.tool_missing)                                                          \
      GTEST_SKIP() << "/usr/bin/python3 with python3-pil not installed: no rosbag2 to test with"; \
    ASSERT_TRUE(dkvins_bag2_result.ok) << dkvins_bag2_result.log;                                 \
  } while (0)
