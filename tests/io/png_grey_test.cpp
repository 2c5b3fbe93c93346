// io::DecodePngGrey against OpenCV's libpng decoding, on PNGs it writes, on the real EuRoC slice and
// on PNGs built here with each of the five row filters; and its verdicts on other kinds and damage.
#include "io/png_grey.h"

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <libdeflate.h>
#include <opencv2/imgcodecs.hpp>

#include "support/test_paths.h"

namespace dkvins::io {
namespace {

namespace fs = std::filesystem;

void Put32(std::vector<uint8_t>* out, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out->push_back(static_cast<uint8_t>(v >> s));
}

void PutChunk(std::vector<uint8_t>* png, const char* type, const std::vector<uint8_t>& body) {
  Put32(png, static_cast<uint32_t>(body.size()));
  std::vector<uint8_t> typed(type, type + 4);
  typed.insert(typed.end(), body.begin(), body.end());
  png->insert(png->end(), typed.begin(), typed.end());
  Put32(png, libdeflate_crc32(0, typed.data(), typed.size()));
}

// An 8-bit grey PNG of img whose row y uses filter filter_of(y) (types above 4 are written as
// given, for the damage tests); its header says header_rows rows (img.rows for a valid file).
template <typename FilterOf>
std::vector<uint8_t> EncodeWithFilters(const cv::Mat& img, FilterOf filter_of, int header_rows) {
  const int w = img.cols;
  std::vector<uint8_t> raw;
  for (int y = 0; y < img.rows; ++y) {
    const int type = filter_of(y);
    raw.push_back(static_cast<uint8_t>(type));
    const uint8_t* cur = img.ptr<uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const int a = x > 0 ? cur[x - 1] : 0, b = y > 0 ? img.ptr<uint8_t>(y - 1)[x] : 0;
      const int c = x > 0 && y > 0 ? img.ptr<uint8_t>(y - 1)[x - 1] : 0;
      const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
      const int paeth = pa <= pb && pa <= pc ? a : (pb <= pc ? b : c);
      const int prediction = type == 1 ? a : type == 2 ? b : type == 3 ? (a + b) / 2 : type == 4 ? paeth : 0;
      raw.push_back(static_cast<uint8_t>(cur[x] - prediction));
    }
  }
  libdeflate_compressor* c = libdeflate_alloc_compressor(6);
  std::vector<uint8_t> z(libdeflate_zlib_compress_bound(c, raw.size()));
  z.resize(libdeflate_zlib_compress(c, raw.data(), raw.size(), z.data(), z.size()));
  libdeflate_free_compressor(c);
  std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<uint8_t> header;
  Put32(&header, static_cast<uint32_t>(w));
  Put32(&header, static_cast<uint32_t>(header_rows));
  header.insert(header.end(), {8, 0, 0, 0, 0});  // depth 8, grey, deflate, adaptive filtering, no interlace
  PutChunk(&png, "IHDR", header);
  PutChunk(&png, "tEXt", {'C', 'o', 'm', 'm', 'e', 'n', 't', 0, 'x'});  // ancillary: skipped
  const size_t half = z.size() / 2;  // two IDAT chunks: the stream spans them
  PutChunk(&png, "IDAT", std::vector<uint8_t>(z.begin(), z.begin() + static_cast<long>(half)));
  PutChunk(&png, "IDAT", std::vector<uint8_t>(z.begin() + static_cast<long>(half), z.end()));
  PutChunk(&png, "IEND", {});
  return png;
}

cv::Mat TexturedImage(int cols, int rows) {
  cv::Mat img(rows, cols, CV_8UC1);
  cv::randu(img, 0, 256);
  for (int y = 0; y < rows; ++y)  // smooth left part, noise on the right: the filters differ
    for (int x = 0; x < cols / 2; ++x) img.at<uint8_t>(y, x) = static_cast<uint8_t>((3 * x + 5 * y) & 0xff);
  return img;
}

bool SameImage(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
}

cv::Mat Decode(const std::vector<uint8_t>& png, PngGreyStatus expected = PngGreyStatus::kDecoded) {
  cv::Mat out;
  std::string error;
  EXPECT_EQ(DecodePngGrey(png.data(), png.size(), &out, &error), expected) << error;
  return out;
}

TEST(PngGrey, EveryRowFilterDecodesToTheImageAndAgreesWithOpenCv) {
  for (const cv::Size size : {cv::Size(752, 480), cv::Size(1, 1), cv::Size(7, 5), cv::Size(33, 12)}) {
    const cv::Mat img = TexturedImage(size.width, size.height);
    for (int only = -1; only <= 4; ++only) {  // one filter for all rows, then all five in turn
      const auto png = EncodeWithFilters(img, [&](int y) { return only >= 0 ? only : y % 5; }, img.rows);
      EXPECT_TRUE(SameImage(Decode(png), img)) << size << " filter " << only;
      EXPECT_TRUE(SameImage(cv::imdecode(png, cv::IMREAD_GRAYSCALE), img)) << size << " filter " << only;
    }
  }
}

// Paeth rows are decoded side by side (16, then 4 at a time): runs of every length from 1 to 9 and around 16 and 32
// between other filters, and a run cut short by the image's last row, must give the same pixels.
TEST(PngGrey, RunsOfPaethRowsOfEveryLengthDecodeExactly) {
  std::vector<int> filters;
  for (const int run : {1, 2, 3, 4, 5, 6, 7, 8, 9, 15, 16, 17, 31, 32, 33}) {
    filters.insert(filters.end(), static_cast<size_t>(run), 4);
    filters.push_back(run % 4);  // 1, 2, 3, 0 in turn: Sub, Up, Average, None
  }
  filters.insert(filters.end(), 20, 4);
  for (const int width : {1, 2, 17, 61, 752}) {
    const cv::Mat img = TexturedImage(width, static_cast<int>(filters.size()));
    const auto png = EncodeWithFilters(img, [&](int y) { return filters[static_cast<size_t>(y)]; }, img.rows);
    EXPECT_TRUE(SameImage(Decode(png), img)) << "width " << width;
    EXPECT_TRUE(SameImage(cv::imdecode(png, cv::IMREAD_GRAYSCALE), img)) << "width " << width;
  }
}

TEST(PngGrey, MatchesOpenCvOnThePngsItWrites) {
  const cv::Mat img = TexturedImage(752, 480);
  for (const int level : {0, 1, 3, 9})
    for (const int strategy : {cv::IMWRITE_PNG_STRATEGY_DEFAULT, cv::IMWRITE_PNG_STRATEGY_FILTERED,
                               cv::IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY, cv::IMWRITE_PNG_STRATEGY_RLE,
                               cv::IMWRITE_PNG_STRATEGY_FIXED}) {
      std::vector<uint8_t> png;
      ASSERT_TRUE(cv::imencode(".png", img, png, {cv::IMWRITE_PNG_COMPRESSION, level, cv::IMWRITE_PNG_STRATEGY, strategy}));
      EXPECT_TRUE(SameImage(Decode(png), img)) << "level " << level << " strategy " << strategy;
    }
}

TEST(PngGrey, MatchesOpenCvOnTheRealEurocSlice) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  int compared = 0;
  for (const char* cam : {"cam0", "cam1"}) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(test::SharedDir() / "data/euroc_v101_micro/mav0" / cam / "data"))
      if (e.path().extension() == ".png") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    files.resize(std::min<size_t>(files.size(), 12));
    for (const fs::path& f : files) {
      std::string error;
      const cv::Mat ours = ReadGreyImageFile(f.string(), &error);
      std::ifstream in(f, std::ios::binary);
      const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      EXPECT_TRUE(SameImage(Decode(bytes), cv::imread(f.string(), cv::IMREAD_GRAYSCALE))) << f;
      EXPECT_TRUE(SameImage(ours, cv::imread(f.string(), cv::IMREAD_GRAYSCALE))) << f << ": " << error;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 24);
}

TEST(PngGrey, OtherKindsAreLeftToOpenCv) {
  std::vector<uint8_t> colour, deep, grey;
  cv::Mat bgr(20, 30, CV_8UC3);
  cv::randu(bgr, 0, 256);
  ASSERT_TRUE(cv::imencode(".png", bgr, colour));
  ASSERT_TRUE(cv::imencode(".png", cv::Mat(20, 30, CV_16UC1, cv::Scalar(40000)), deep));
  cv::Mat out;
  std::string error;
  EXPECT_EQ(DecodePngGrey(colour.data(), colour.size(), &out, &error), PngGreyStatus::kOtherKind);
  EXPECT_EQ(DecodePngGrey(deep.data(), deep.size(), &out, &error), PngGreyStatus::kOtherKind);
  const std::string jpeg_like = "\xff\xd8\xff\xe0 not a png";
  EXPECT_EQ(DecodePngGrey(reinterpret_cast<const uint8_t*>(jpeg_like.data()), jpeg_like.size(), &out, &error),
            PngGreyStatus::kOtherKind);
  // ReadGreyImageFile converts them as cv::imread(IMREAD_GRAYSCALE) does.
  const fs::path dir = test::ScratchDir();
  std::ofstream(dir / "colour.png", std::ios::binary).write(reinterpret_cast<const char*>(colour.data()), static_cast<long>(colour.size()));
  const cv::Mat grey_of_colour = ReadGreyImageFile((dir / "colour.png").string(), &error);
  EXPECT_TRUE(SameImage(grey_of_colour, cv::imread((dir / "colour.png").string(), cv::IMREAD_GRAYSCALE)));
}

TEST(PngGrey, DamageIsReportedWithWhatAndWhere) {
  const cv::Mat img = TexturedImage(40, 30);
  const auto good = EncodeWithFilters(img, [](int y) { return y % 5; }, img.rows);
  auto verdict = [](const std::vector<uint8_t>& png) {
    cv::Mat out;
    std::string error;
    EXPECT_EQ(DecodePngGrey(png.data(), png.size(), &out, &error), PngGreyStatus::kCorrupt);
    EXPECT_TRUE(out.empty());
    return error;
  };
  EXPECT_NE(verdict(std::vector<uint8_t>(good.begin(), good.end() - 12)).find("no IEND"), std::string::npos);
  EXPECT_NE(verdict(std::vector<uint8_t>(good.begin(), good.begin() + static_cast<long>(good.size() / 2))).find("runs past the end"), std::string::npos);
  auto flipped = good;
  flipped[good.size() - 40] ^= 0x10;  // inside the second IDAT
  EXPECT_NE(verdict(flipped).find("'IDAT' at byte"), std::string::npos);
  EXPECT_NE(verdict(flipped).find("CRC mismatch"), std::string::npos);
  EXPECT_EQ(verdict(EncodeWithFilters(img, [](int y) { return y == 7 ? 9 : 0; }, img.rows)),
            "PNG row 7 has filter type 9 (0-4 exist)");
  auto none = [](int) { return 0; };
  EXPECT_EQ(verdict(EncodeWithFilters(img.rowRange(0, 20), none, 30)), "PNG image data ends after 20 of 30 rows");
  EXPECT_EQ(verdict(EncodeWithFilters(img, none, 29)), "PNG holds more image data than its size needs");
  auto no_header = good;
  std::copy_n("IHDX", 4, no_header.begin() + 12);
  EXPECT_EQ(verdict(no_header), "PNG chunk 'IHDX' at byte 8: CRC mismatch");
}

TEST(PngGrey, ReadGreyImageFileSaysWhyAFileGivesNoImage) {
  const fs::path dir = test::ScratchDir();
  std::string error;
  EXPECT_TRUE(ReadGreyImageFile((dir / "missing.png").string(), &error).empty());
  EXPECT_EQ(error, "the file is missing or unreadable");
  std::ofstream(dir / "empty.png").close();
  EXPECT_TRUE(ReadGreyImageFile((dir / "empty.png").string(), &error).empty());
  EXPECT_EQ(error, "the file is empty");
  std::ofstream(dir / "text.png") << "this is not a png at all";
  EXPECT_TRUE(ReadGreyImageFile((dir / "text.png").string(), &error).empty());
  EXPECT_EQ(error, "not a decodable image (truncated, or of an unknown format)");
}

}  // namespace
}  // namespace dkvins::io
