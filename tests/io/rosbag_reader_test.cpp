// io/rosbag: bags written by python3-rosbag (the reference writer) from a tiny EuRoC-style folder
// of known pixels and IMU values are read back exactly, for every compression and image
// encoding; damaged bags give DataError naming what is wrong, never a crash.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "io/rosbag/bag_reader.h"
#include "io/rosbag/ros_messages.h"
#include "support/bag_writer.h"
#include "support/test_paths.h"

namespace dkvins::io {
namespace {
namespace fs = std::filesystem;

constexpr int kFrames = 6, kImuPerFrame = 10;
constexpr Timestamp kT0 = 1'403'715'273'262'142'976, kFramePeriod = 50'000'000;

struct TinySequence {
  std::vector<cv::Mat> images[2];
  std::vector<ImuSample> imu;
};

// cam0/cam1 PNGs of random pixels (64x48) at 20 Hz and a 200 Hz IMU with distinct values.
TinySequence WriteTinySequence(const fs::path& seq) {
  TinySequence s;
  std::mt19937 rng(7);
  for (int c = 0; c < 2; ++c) {
    const fs::path cam = seq / "mav0" / ("cam" + std::to_string(c));
    fs::create_directories(cam / "data");
    std::ofstream csv(cam / "data.csv");
    csv << "#timestamp [ns],filename\n";
    for (int i = 0; i < kFrames; ++i) {
      cv::Mat img(48, 64, CV_8U);
      for (int p = 0; p < img.rows * img.cols; ++p) img.data[p] = static_cast<uint8_t>(rng() & 0xff);
      const Timestamp t = kT0 + i * kFramePeriod;
      cv::imwrite((cam / "data" / (std::to_string(t) + ".png")).string(), img);
      csv << t << "," << t << ".png\n";
      s.images[c].push_back(img);
    }
  }
  fs::create_directories(seq / "mav0/imu0");
  std::ofstream csv(seq / "mav0/imu0/data.csv");
  csv.precision(17);
  csv << "#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z\n";
  for (int i = 0; i < kFrames * kImuPerFrame; ++i) {
    ImuSample m;
    m.t = kT0 - 20'000'000 + i * 5'000'000;
    m.gyro = Vec3(0.01 * i, -0.02 * i, 0.125);
    m.accel = Vec3(9.81, 0.1 * i, -1.0 / (i + 1));
    csv << m.t << "," << m.gyro.x() << "," << m.gyro.y() << "," << m.gyro.z() << "," << m.accel.x() << ","
        << m.accel.y() << "," << m.accel.z() << "\n";
    s.imu.push_back(m);
  }
  return s;
}

class RosbagReader : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::ScratchDir();
    seq_ = WriteTinySequence(dir_ / "seq");
  }
  fs::path Bag(const std::string& name) const { return dir_ / (name + ".bag"); }

  // Every message in time order: images equal the PNGs (as grey), IMU samples equal the csv.
  void ExpectExactContent(const fs::path& bag_path) {
    auto bag = BagReader::Open(bag_path.string());
    const auto topics = bag->Topics();
    ASSERT_EQ(topics.size(), 3u);
    EXPECT_EQ(topics[0].topic, "/cam0/image_raw");
    EXPECT_EQ(topics[0].count, static_cast<uint64_t>(kFrames));
    EXPECT_NEAR(topics[0].RateHz(), 20.0, 1e-9);
    EXPECT_EQ(topics[2].topic, "/imu0");
    EXPECT_EQ(topics[2].type, kRosImuType);
    EXPECT_EQ(topics[2].count, seq_.imu.size());
    const auto refs = bag->Select({"/cam0/image_raw", "/cam1/image_raw", "/imu0"});
    ASSERT_EQ(refs.size(), 2u * kFrames + seq_.imu.size());
    size_t imu = 0, img[2] = {0, 0};
    Timestamp last = 0;
    for (const auto& ref : refs) {
      BagMessage m;
      std::string err;
      ASSERT_TRUE(bag->Read(ref, &m, &err)) << err;
      EXPECT_GE(m.time, last);
      last = m.time;
      if (m.connection->topic == "/imu0") {
        const ImuSample s = DecodeRosImu(m.data, "imu");
        ASSERT_LT(imu, seq_.imu.size());
        EXPECT_EQ(s.t, seq_.imu[imu].t);
        EXPECT_EQ(s.gyro, seq_.imu[imu].gyro);
        EXPECT_EQ(s.accel, seq_.imu[imu].accel);
        ++imu;
      } else {
        const int c = m.connection->topic == "/cam0/image_raw" ? 0 : 1;
        const RosImage im = DecodeRosImage(m.connection->type, m.data, "image");
        ASSERT_LT(img[c], static_cast<size_t>(kFrames));
        EXPECT_EQ(im.stamp, kT0 + static_cast<Timestamp>(img[c]) * kFramePeriod);
        ASSERT_EQ(im.grey.size(), seq_.images[c][img[c]].size());
        EXPECT_EQ(cv::norm(im.grey, seq_.images[c][img[c]], cv::NORM_INF), 0.0) << "cam" << c << " image " << img[c];
        ++img[c];
      }
    }
    EXPECT_EQ(imu, seq_.imu.size());
  }

  fs::path dir_;
  TinySequence seq_;
};

TEST_F(RosbagReader, UncompressedBagReadsBackExactly) {
  DKVINS_WRITE_BAG_OR_SKIP(dir_ / "seq", Bag("none"), "none");
  ExpectExactContent(Bag("none"));
}

TEST_F(RosbagReader, Bz2BagReadsBackExactly) {
  DKVINS_WRITE_BAG_OR_SKIP(dir_ / "seq", Bag("bz2"), "bz2");
  ExpectExactContent(Bag("bz2"));
  EXPECT_EQ(BagReader::Open(Bag("bz2").string())->chunks().front().compression, "bz2");
}

TEST_F(RosbagReader, Lz4BagFromRoslz4IsAnLz4FrameAndReadsBackExactly) {
  DKVINS_WRITE_BAG_OR_SKIP(dir_ / "seq", Bag("lz4"), "lz4");
  ExpectExactContent(Bag("lz4"));
  EXPECT_EQ(BagReader::Open(Bag("lz4").string())->chunks().front().compression, "lz4");
}

TEST_F(RosbagReader, ColourAndCompressedImagesDecodeToTheSameGrey) {
  for (const std::string enc : {"bgr8", "rgb8", "png"}) {
    SCOPED_TRACE(enc);
    DKVINS_WRITE_BAG_OR_SKIP(dir_ / "seq", Bag(enc), "lz4", enc);
    ExpectExactContent(Bag(enc));
  }
}

TEST_F(RosbagReader, ManySmallChunksAreReadInTimeOrderWithABoundedCache) {
  DKVINS_WRITE_BAG_OR_SKIP(dir_ / "seq", Bag("small_chunks"), "bz2", "mono8", "--chunk-kib 4");
  auto bag = BagReader::Open(Bag("small_chunks").string());
  EXPECT_GE(bag->chunks().size(), static_cast<size_t>(2 * kFrames - 1));
  ExpectExactContent(Bag("small_chunks"));
}

// ---- damage ----

std::vector<uint8_t> ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void WriteAll(const fs::path& p, const std::vector<uint8_t>& b) {
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

std::string OpenError(const fs::path& p) {
  try {
    BagReader::Open(p.string());
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

// Offset of the "op=" value byte in the header of the record at `record`.
size_t OpByteOf(const std::vector<uint8_t>& b, uint64_t record) {
  const std::string op = "op=";
  auto it = std::search(b.begin() + static_cast<std::ptrdiff_t>(record), b.end(), op.begin(), op.end());
  return static_cast<size_t>(it - b.begin()) + op.size();
}

TEST_F(RosbagReader, NotABagAndTruncatedBagsAreRefusedWithTheReason) {
  DKVINS_WRITE_BAG_OR_SKIP(dir_ / "seq", Bag("good"), "bz2");
  const std::vector<uint8_t> good = ReadAll(Bag("good"));
  WriteAll(Bag("text"), std::vector<uint8_t>{'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd', '!', '\n', '!'});
  EXPECT_NE(OpenError(Bag("text")).find("not a ROS bag"), std::string::npos) << OpenError(Bag("text"));
  std::vector<uint8_t> v12 = good;
  std::memcpy(v12.data(), "#ROSBAG V1.2\n", 13);
  WriteAll(Bag("v12"), v12);
  EXPECT_NE(OpenError(Bag("v12")).find("format '1.2' is not supported"), std::string::npos) << OpenError(Bag("v12"));
  // Cut inside the chunk section: the index at the end is gone.
  WriteAll(Bag("cut"), std::vector<uint8_t>(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(good.size() / 2)));
  EXPECT_NE(OpenError(Bag("cut")).find("lies outside the file"), std::string::npos) << OpenError(Bag("cut"));
  EXPECT_NE(OpenError(Bag("cut")).find("truncated"), std::string::npos);
  // Cut inside the index section (the last chunk info record).
  WriteAll(Bag("cut_index"), std::vector<uint8_t>(good.begin(), good.end() - 10));
  EXPECT_NE(OpenError(Bag("cut_index")).find("truncated bag?"), std::string::npos) << OpenError(Bag("cut_index"));
}

TEST_F(RosbagReader, BagsAreRecognizedByExtensionOrByTheirFirstLine) {
  DKVINS_WRITE_BAG_OR_SKIP(dir_ / "seq", Bag("good"), "none");
  fs::copy_file(Bag("good"), dir_ / "recording");
  EXPECT_TRUE(IsRosbagPath((dir_ / "recording").string()));
  EXPECT_TRUE(IsRosbagPath((dir_ / "absent.bag").string()));  // named a bag: opened as one, and its error says so
  EXPECT_FALSE(IsRosbagPath((dir_ / "seq").string()));
  EXPECT_FALSE(IsRosbagPath((dir_ / "seq/mav0/cam0/data.csv").string()));
}

TEST_F(RosbagReader, WrongOpCodesAndSizesAreRefusedNamingTheRecord) {
  DKVINS_WRITE_BAG_OR_SKIP(dir_ / "seq", Bag("good"), "bz2", "mono8", "--chunk-kib 4");
  const std::vector<uint8_t> good = ReadAll(Bag("good"));
  const BagChunkInfo chunk = BagReader::Open(Bag("good").string())->chunks().at(1);
  std::vector<uint8_t> bad_op = good;
  bad_op[OpByteOf(good, chunk.position)] = 0x09;
  WriteAll(Bag("bad_op"), bad_op);
  EXPECT_NE(OpenError(Bag("bad_op")).find("expected a chunk record (op 0x05), found op 0x09 (unknown)"), std::string::npos)
      << OpenError(Bag("bad_op"));
  // The chunk's data length 100 bytes short: the index data records after it are misplaced.
  std::vector<uint8_t> short_len = good;
  uint32_t len = 0;
  std::memcpy(&len, &good[chunk.data_offset - 4], 4);
  len -= 100;
  std::memcpy(&short_len[chunk.data_offset - 4], &len, 4);
  WriteAll(Bag("short_len"), short_len);
  EXPECT_NE(OpenError(Bag("short_len")), "");
  // A data length past the end of the file.
  std::vector<uint8_t> huge_len = good;
  len = 0xfffffff0u;
  std::memcpy(&huge_len[chunk.data_offset - 4], &len, 4);
  WriteAll(Bag("huge_len"), huge_len);
  EXPECT_NE(OpenError(Bag("huge_len")).find("runs past the end of the file"), std::string::npos) << OpenError(Bag("huge_len"));
}

TEST_F(RosbagReader, CorruptChunkDataFailOnlyThatChunksMessagesWithTheReason) {
  for (const std::string comp : {"bz2", "lz4", "none"}) {
    SCOPED_TRACE(comp);
    DKVINS_WRITE_BAG_OR_SKIP(dir_ / "seq", Bag(comp), comp, "mono8", "--chunk-kib 4");
    std::vector<uint8_t> b = ReadAll(Bag(comp));
    const auto clean = BagReader::Open(Bag(comp).string());
    const BagChunkInfo chunk = clean->chunks().at(2);
    if (comp == "none") {
      // Uncompressed: damage the chunk's size field instead.
      const uint32_t wrong = chunk.uncompressed_size + 7;
      const std::string size_field = "size=";
      auto it = std::search(b.begin() + static_cast<std::ptrdiff_t>(chunk.position), b.end(), size_field.begin(), size_field.end());
      std::memcpy(&*(it + 5), &wrong, 4);
    } else {
      for (size_t i = 16; i < 48; ++i) b[chunk.data_offset + i] ^= 0x5a;
    }
    WriteAll(Bag(comp + "_damaged"), b);
    auto bag = BagReader::Open(Bag(comp + "_damaged").string());
    int failed = 0, read = 0;
    std::string err;
    for (const auto& ref : bag->index()) {
      BagMessage m;
      std::string e;
      if (bag->Read(ref, &m, &e)) {
        ++read;
        EXPECT_NE(ref.chunk, 2u);
      } else {
        ++failed;
        EXPECT_EQ(ref.chunk, 2u);
        err = e;
      }
    }
    EXPECT_GT(failed, 0);
    EXPECT_GT(read, failed);
    EXPECT_NE(err.find("chunk 2 at offset " + std::to_string(chunk.position)), std::string::npos) << err;
  }
}

// A byte flipped anywhere or a cut anywhere: DataError or a clean read, nothing else.
TEST_F(RosbagReader, AnyFlippedByteOrCutGivesDataErrorOrCleanRead) {
  DKVINS_WRITE_BAG_OR_SKIP(dir_ / "seq", Bag("good"), "lz4", "mono8", "--chunk-kib 8 --max-frames 2");
  const std::vector<uint8_t> good = ReadAll(Bag("good"));
  std::mt19937 rng(3);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<uint8_t> b = good;
    if (trial % 3 == 0)
      b.resize(rng() % b.size());
    else
      b[rng() % b.size()] ^= static_cast<uint8_t>(1 + rng() % 255);
    WriteAll(Bag("mutant"), b);
    try {
      auto bag = BagReader::Open(Bag("mutant").string());
      for (const auto& ref : bag->index()) {
        BagMessage m;
        std::string e;
        if (!bag->Read(ref, &m, &e)) continue;
        try {
          if (m.connection->type == kRosImuType)
            DecodeRosImu(m.data, "imu");
          else
            DecodeRosImage(m.connection->type, m.data, "image");
        } catch (const DataError&) {
        }
      }
    } catch (const DataError& e) {
      EXPECT_NE(std::string(e.what()).find(Bag("mutant").string()), std::string::npos) << e.what();
    }
  }
}

// ---- message decoders on hand-serialized messages ----

struct Writer {
  std::vector<uint8_t> b;
  template <typename T>
  void Put(T v) {
    const auto* p = reinterpret_cast<const uint8_t*>(&v);
    b.insert(b.end(), p, p + sizeof(T));
  }
  void Str(const std::string& s) {
    Put<uint32_t>(static_cast<uint32_t>(s.size()));
    b.insert(b.end(), s.begin(), s.end());
  }
  void Header(uint32_t secs, uint32_t nsecs) {
    Put<uint32_t>(1);
    Put<uint32_t>(secs);
    Put<uint32_t>(nsecs);
    Str("cam");
  }
};

std::vector<uint8_t> ImageMessage(uint32_t w, uint32_t h, const std::string& enc, uint32_t step, uint32_t data_size) {
  Writer m;
  m.Header(5, 7);
  m.Put<uint32_t>(h);
  m.Put<uint32_t>(w);
  m.Str(enc);
  m.Put<uint8_t>(0);
  m.Put<uint32_t>(step);
  m.Str(std::string(data_size, '\x10'));
  return m.b;
}

std::string DecodeError(const std::vector<uint8_t>& data, const std::string& type = kRosImageType) {
  try {
    DecodeRosImage(type, data, "bag: /cam0 at 5 s");
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

TEST(RosMessages, ImageDecodesWithStepPaddingAndStamp) {
  const RosImage img = DecodeRosImage(kRosImageType, ImageMessage(3, 2, "mono8", 4, 8), "x");
  EXPECT_EQ(img.stamp, 5'000'000'007);
  EXPECT_EQ(img.grey.cols, 3);
  EXPECT_EQ(img.grey.rows, 2);
  EXPECT_EQ(img.grey.at<uint8_t>(1, 2), 0x10);
}

TEST(RosMessages, BadImagesNameTheProblem) {
  EXPECT_NE(DecodeError(ImageMessage(3, 2, "mono16", 6, 12)).find("'mono16' is not supported"), std::string::npos);
  EXPECT_NE(DecodeError(ImageMessage(3, 2, "mono8", 2, 6)).find("row step 2 is shorter than 3 pixels"), std::string::npos);
  EXPECT_NE(DecodeError(ImageMessage(3, 2, "bgr8", 9, 17)).find("needs 18 bytes, the message holds 17"), std::string::npos);
  std::vector<uint8_t> cut = ImageMessage(3, 2, "mono8", 3, 6);
  cut.resize(cut.size() - 3);
  EXPECT_NE(DecodeError(cut).find("bag: /cam0 at 5 s: image data needs 6 bytes, only 3 left"), std::string::npos)
      << DecodeError(cut);
  Writer jpeg;
  jpeg.Header(1, 0);
  jpeg.Str("jpeg");
  jpeg.Str("not a jpeg");
  EXPECT_NE(DecodeError(jpeg.b, kRosCompressedImageType).find("cannot decode the 'jpeg' image"), std::string::npos);
  EXPECT_NE(DecodeError(jpeg.b, kRosImuType).find("is not an image"), std::string::npos);
}

TEST(RosMessages, ImuDecodesRatesAndAccelerationsAndRejectsShortData) {
  Writer m;
  m.Header(2, 500);
  for (int i = 0; i < 13; ++i) m.Put<double>(-1);  // orientation + covariance
  for (double v : {0.1, 0.2, 0.3}) m.Put<double>(v);
  for (int i = 0; i < 9; ++i) m.Put<double>(-1);
  for (double v : {9.7, 0.5, -0.25}) m.Put<double>(v);
  for (int i = 0; i < 9; ++i) m.Put<double>(-1);
  const ImuSample s = DecodeRosImu(m.b, "imu");
  EXPECT_EQ(s.t, 2'000'000'500);
  EXPECT_EQ(s.gyro, Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ(s.accel, Vec3(9.7, 0.5, -0.25));
  m.b.resize(m.b.size() - 8);
  EXPECT_THROW(DecodeRosImu(m.b, "imu"), DataError);
}

}  // namespace
}  // namespace dkvins::io
