// io/rosbag2/cdr_reader.h and cdr_messages.h on hand-built CDR buffers: alignment relative to the
// end of the encapsulation header, both byte orders, and damaged messages refused by name.
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/rosbag2/cdr_messages.h"
#include "io/rosbag2/cdr_reader.h"
#include "support/error_text.h"

namespace dkvins::io {
namespace {

// A CDR writer for the tests: XCDR1 rules, little or big endian.
class CdrBytes {
 public:
  explicit CdrBytes(bool big = false) : big_(big) { bytes_ = {0, static_cast<uint8_t>(big ? 0 : 1), 0, 0}; }
  template <typename T>
  CdrBytes& Put(T v) {
    while ((bytes_.size() - 4) % sizeof(T)) bytes_.push_back(0xAB);  // padding: any value
    uint8_t b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big_)
      for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    bytes_.insert(bytes_.end(), b, b + sizeof(T));
    return *this;
  }
  CdrBytes& Str(const std::string& s) {
    Put<uint32_t>(static_cast<uint32_t>(s.size() + 1));
    bytes_.insert(bytes_.end(), s.begin(), s.end());
    bytes_.push_back(0);
    return *this;
  }
  CdrBytes& Seq(const std::vector<uint8_t>& v) {
    Put<uint32_t>(static_cast<uint32_t>(v.size()));
    bytes_.insert(bytes_.end(), v.begin(), v.end());
    return *this;
  }
  CdrBytes& Header(int32_t sec, uint32_t nsec, const std::string& frame) {
    return Put<int32_t>(sec).Put<uint32_t>(nsec).Str(frame);
  }
  std::vector<uint8_t> bytes() const { return bytes_; }

 private:
  bool big_;
  std::vector<uint8_t> bytes_;
};

std::vector<uint8_t> MonoImage(bool big, const std::string& frame, uint32_t w = 3, uint32_t h = 2) {
  std::vector<uint8_t> px(static_cast<size_t>(w) * h);
  for (size_t i = 0; i < px.size(); ++i) px[i] = static_cast<uint8_t>(10 * i);
  // frame "c" (length 2) leaves the next uint32 at body offset 14: 2 bytes of padding.
  return CdrBytes(big).Header(12, 345, frame).Put<uint32_t>(h).Put<uint32_t>(w).Str("mono8").Put<uint8_t>(0)
      .Put<uint32_t>(w).Seq(px).bytes();
}

TEST(CdrMessages, ImageDecodesWithAlignmentInBothByteOrders) {
  for (const bool big : {false, true})
    for (const std::string frame : {"c", "cam0", "camera_left"}) {
      const RosImage img = DecodeCdrImage(kRos2ImageType, MonoImage(big, frame), "test");
      EXPECT_EQ(img.stamp, 12'000'000'345) << big << frame;
      ASSERT_EQ(img.grey.rows, 2);
      ASSERT_EQ(img.grey.cols, 3);
      EXPECT_EQ(img.grey.at<uint8_t>(1, 2), 50);
    }
}

TEST(CdrMessages, ImuDecodesGyroAndAccel) {
  CdrBytes b;
  b.Header(-1, 999'999'999, "imu");  // just before 1970: negative seconds
  for (int i = 0; i < 4 + 9; ++i) b.Put<double>(i == 3 ? 1.0 : 0.0);
  for (double v : {0.1, -0.2, 0.3}) b.Put<double>(v);
  for (int i = 0; i < 9; ++i) b.Put<double>(0.0);
  for (double v : {9.7, 0.5, -1.0}) b.Put<double>(v);
  for (int i = 0; i < 9; ++i) b.Put<double>(0.0);
  const ImuSample s = DecodeCdrImu(b.bytes(), "test");
  EXPECT_EQ(s.t, -1);
  EXPECT_EQ(s.gyro, Vec3(0.1, -0.2, 0.3));
  EXPECT_EQ(s.accel, Vec3(9.7, 0.5, -1.0));
}

TEST(CdrMessages, CompressedImageDecodesPng) {
  const std::vector<uint8_t> not_png = {1, 2, 3};
  const auto bytes = CdrBytes().Header(1, 2, "cam0").Str("png").Seq(not_png).bytes();
  EXPECT_NE(test::ErrorOf<DataError>([&] { DecodeCdrImage(kRos2CompressedImageType, bytes, "m"); })
                .find("m: cannot decode the 'png' image"),
            std::string::npos);
}

TEST(CdrMessages, DamagedMessagesAreRefusedNamingWhat) {
  auto err = [](const std::vector<uint8_t>& b) {
    return test::ErrorOf<DataError>([&] { DecodeCdrImage(kRos2ImageType, b, "bag: /cam0 at 1 s"); });
  };
  std::vector<uint8_t> full = MonoImage(false, "cam0");
  EXPECT_NE(err({0, 1}).find("no encapsulation header"), std::string::npos);
  std::vector<uint8_t> pl = full;
  pl[1] = 3;  // PL_CDR_LE
  EXPECT_NE(err(pl).find("CDR representation 0x0003 not supported"), std::string::npos);
  for (size_t cut : {size_t(6), size_t(20), full.size() - 1}) {
    const std::vector<uint8_t> part(full.begin(), full.begin() + static_cast<long>(cut));
    EXPECT_NE(err(part).find("bag: /cam0 at 1 s: "), std::string::npos) << cut;
    EXPECT_NE(err(part).find("truncated or wrong length"), std::string::npos) << cut << ": " << err(part);
  }
  const auto big_image = CdrBytes().Header(0, 0, "c").Put<uint32_t>(2).Put<uint32_t>(3).Str("mono8").Put<uint8_t>(0)
                             .Put<uint32_t>(3).Seq({1, 2, 3}).bytes();  // 3 bytes for 2x3
  EXPECT_NE(err(big_image).find("needs 6 bytes, the message holds 3"), std::string::npos);
  const auto bayer = CdrBytes().Header(0, 0, "c").Put<uint32_t>(1).Put<uint32_t>(1).Str("bayer_rggb8")
                         .Put<uint8_t>(0).Put<uint32_t>(1).Seq({1}).bytes();
  EXPECT_NE(err(bayer).find("encoding 'bayer_rggb8' is not supported"), std::string::npos);
  const auto bad_ns = CdrBytes().Header(0, 1'000'000'000, "c").bytes();
  EXPECT_NE(err(bad_ns).find("nanosec"), std::string::npos);
  auto no_nul = CdrBytes().Put<int32_t>(0).Put<uint32_t>(0).Put<uint32_t>(2).bytes();
  no_nul.push_back('a');
  no_nul.push_back('b');
  EXPECT_NE(err(no_nul).find("not NUL-terminated"), std::string::npos);
}

TEST(CdrMessages, ImageTypeIsDispatchedByTheGenericDecoders) {
  const RosImage img = DecodeRosImage(kRos2ImageType, MonoImage(false, "cam0"), "test");
  EXPECT_EQ(img.grey.cols, 3);
  EXPECT_TRUE(IsImageMessageType(kRos2CompressedImageType));
  EXPECT_TRUE(IsImuMessageType(kRos2ImuType));
  EXPECT_FALSE(IsImuMessageType("sensor_msgs/msg/MagneticField"));
}

}  // namespace
}  // namespace dkvins::io
