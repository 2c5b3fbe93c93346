// io/rosbag/bag_writer: bags written by dkvins' own writer are read back exactly by the reader
// (every message, its time, connection and bytes; the images and IMU samples they encode), over
// many chunks and with connections that appear late; python3-rosbag, the reference reader, reads
// them as well; bad input gives an error, not a broken file.
#include "io/rosbag/bag_writer.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <random>

#include "core/error.h"
#include "io/rosbag/bag_reader.h"
#include "io/rosbag/ros_messages.h"
#include "support/test_paths.h"

namespace dkvins::io {
namespace {
namespace fs = std::filesystem;

constexpr Timestamp kT0 = 1'403'715'273'262'142'976;

struct Written {
  std::vector<cv::Mat> images;
  std::vector<ImuSample> imu;
};

// 12 images of random pixels (40x30) at 20 Hz and a 200 Hz IMU (the IMU connection first seen
// with the first sample, the image one with the first image), in time order, into small chunks.
Written WriteSmallBag(const fs::path& path) {
  Written w;
  std::mt19937 rng(3);
  BagWriter bag(path.string(), 2000);
  const uint32_t imu = bag.AddConnection("/imu0", kRosImuType, RosMd5ForType(kRosImuType), RosMessageDefinition(kRosImuType));
  const uint32_t cam =
      bag.AddConnection("/cam0/image_raw", kRosImageType, RosMd5ForType(kRosImageType), RosMessageDefinition(kRosImageType));
  for (int k = 0; k < 12; ++k) {
    for (int i = 0; i < 10; ++i) {
      ImuSample s;
      s.t = kT0 + k * 50'000'000 + i * 5'000'000;
      for (int a = 0; a < 3; ++a) {
        s.gyro[a] = 0.01 * static_cast<double>(rng() % 1000) - 5.0;
        s.accel[a] = 0.02 * static_cast<double>(rng() % 1000) - 10.0;
      }
      bag.Write(imu, s.t, SerializeRosImu(s, "imu0", static_cast<uint32_t>(w.imu.size())));
      w.imu.push_back(s);
    }
    cv::Mat img(30, 40, CV_8U);
    for (int p = 0; p < img.rows * img.cols; ++p) img.data[p] = static_cast<uint8_t>(rng() & 0xff);
    const Timestamp t = kT0 + k * 50'000'000 + 2'500'000;
    bag.Write(cam, t, SerializeRosMono8Image(t, "cam0", static_cast<uint32_t>(k), img));
    w.images.push_back(img);
  }
  bag.Close();
  return w;
}

TEST(RosbagWriter, WrittenBagReadsBackExactlyOverManyChunks) {
  const fs::path path = test::ScratchDir() / "small.bag";
  const Written w = WriteSmallBag(path);
  const auto reader = BagReader::Open(path.string());
  ASSERT_EQ(reader->connections().size(), 2u);
  EXPECT_EQ(reader->connections()[0].topic, "/imu0");
  EXPECT_EQ(reader->connections()[1].type, kRosImageType);
  EXPECT_EQ(reader->connections()[1].md5sum, RosMd5ForType(kRosImageType));
  EXPECT_GT(reader->chunks().size(), 10u);  // 2000-byte chunks: one image (1200 px) each
  ASSERT_EQ(reader->index().size(), w.imu.size() + w.images.size());
  size_t n_img = 0, n_imu = 0;
  Timestamp last = 0;
  for (const BagMessageRef& ref : reader->index()) {
    BagMessage m;
    std::string err;
    ASSERT_TRUE(reader->Read(ref, &m, &err)) << err;
    EXPECT_GE(m.time, last);  // in time order
    last = m.time;
    if (m.connection->type == kRosImuType) {
      const ImuSample s = DecodeRosImu(m.data, "test");
      const ImuSample& e = w.imu[n_imu++];
      EXPECT_EQ(s.t, e.t);
      EXPECT_EQ(m.time, e.t);
      EXPECT_EQ(s.gyro, e.gyro);
      EXPECT_EQ(s.accel, e.accel);
    } else {
      const RosImage img = DecodeRosImage(m.connection->type, m.data, "test");
      const cv::Mat& e = w.images[n_img++];
      EXPECT_EQ(img.stamp, m.time);
      ASSERT_EQ(img.grey.size(), e.size());
      EXPECT_EQ(cv::norm(img.grey, e, cv::NORM_INF), 0.0);
    }
  }
  EXPECT_EQ(n_img, w.images.size());
  EXPECT_EQ(n_imu, w.imu.size());
}

// The reference reader (Debian's python3-rosbag) reads the same bag: topics, counts, a pixel and
// an IMU value. Skipped where it is not installed.
TEST(RosbagWriter, Python3RosbagReadsTheWrittenBag) {
  if (std::system("/usr/bin/python3 -c 'import rosbag' > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "python3-rosbag is not installed (apt-get install python3-rosbag)";
  const fs::path dir = test::ScratchDir();
  const Written w = WriteSmallBag(dir / "small.bag");
  const fs::path script = dir / "read.py", out = dir / "read.txt";
  std::ofstream(script) << "import sys, rosbag\n"
                           "b = rosbag.Bag(sys.argv[1])\n"
                           "info = b.get_type_and_topic_info().topics\n"
                           "img = next(m for _, m, _ in b.read_messages(topics=['/cam0/image_raw']))\n"
                           "imu = next(m for _, m, _ in b.read_messages(topics=['/imu0']))\n"
                           "print(info['/cam0/image_raw'].message_count, info['/imu0'].message_count, img.encoding, "
                           "img.width, img.height, bytearray(img.data)[5], repr(imu.angular_velocity.y))\n";
  const std::string cmd = "/usr/bin/python3 '" + script.string() + "' '" + (dir / "small.bag").string() + "' > '" +
                          out.string() + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << std::ifstream(out).rdbuf();
  std::ifstream in(out);
  int images = 0, imus = 0, width = 0, height = 0, pixel = 0;
  std::string encoding, gyro_y;
  in >> images >> imus >> encoding >> width >> height >> pixel >> gyro_y;
  EXPECT_EQ(images, 12);
  EXPECT_EQ(imus, 120);
  EXPECT_EQ(encoding, "mono8");
  EXPECT_EQ(width, 40);
  EXPECT_EQ(height, 30);
  EXPECT_EQ(pixel, w.images[0].data[5]);
  EXPECT_EQ(std::stod(gyro_y), w.imu[0].gyro.y());
}

TEST(RosbagWriter, BadInputIsAnErrorNotABrokenFile) {
  EXPECT_THROW(BagWriter("/no/such/folder/x.bag"), Error);
  const fs::path path = test::ScratchDir() / "bad.bag";
  BagWriter bag(path.string());
  const uint32_t c = bag.AddConnection("/imu0", kRosImuType, RosMd5ForType(kRosImuType), "");
  EXPECT_THROW(bag.Write(c + 1, kT0, {}), Error);   // unknown connection
  EXPECT_THROW(bag.Write(c, -1, {}), Error);        // before the bag format's epoch
  EXPECT_THROW(SerializeRosMono8Image(kT0, "cam0", 0, cv::Mat(4, 4, CV_32F)), Error);
  ImuSample s;
  s.t = kT0;
  bag.Write(c, s.t, SerializeRosImu(s, "imu0", 0));
  bag.Close();
  const auto reader = BagReader::Open(path.string());  // what was accepted is a valid bag
  EXPECT_EQ(reader->index().size(), 1u);
  EXPECT_THROW(bag.Write(c, kT0, {}), Error);  // closed
}

}  // namespace
}  // namespace dkvins::io
