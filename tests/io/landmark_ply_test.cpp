// io/landmark_ply.h: the coloured landmark cloud written and read back, the ascii and
// double-precision variants other tools write, and damaged files refused with a clear error.
#include <fstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/landmark_ply.h"
#include "support/error_text.h"
#include "support/test_paths.h"

namespace dkvins::io {
namespace {

std::vector<ColoredPoint> SomePoints() {
  std::vector<ColoredPoint> p(4);
  for (int i = 0; i < 4; ++i) {
    p[static_cast<size_t>(i)].p_W = Vec3(i, -0.5 * i, 2.25 + i);
    p[static_cast<size_t>(i)].r = static_cast<std::uint8_t>(10 * i);
    p[static_cast<size_t>(i)].g = static_cast<std::uint8_t>(20 * i);
    p[static_cast<size_t>(i)].b = 255;
  }
  return p;
}

TEST(LandmarkPly, BinaryRoundTripKeepsCountPositionsAndColours) {
  const auto path = (test::ScratchDir() / "landmarks.ply").string();
  const auto pts = SomePoints();
  WriteLandmarkPly(path, pts);
  const auto back = ReadLandmarkPly(path);
  ASSERT_EQ(back.size(), pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    EXPECT_LT((back[i].p_W - pts[i].p_W).norm(), 1e-6);  // stored as float
    EXPECT_EQ(back[i].r, pts[i].r);
    EXPECT_EQ(back[i].g, pts[i].g);
    EXPECT_EQ(back[i].b, pts[i].b);
  }
}

TEST(LandmarkPly, EmptyCloudIsAValidFile) {
  const auto path = (test::ScratchDir() / "landmarks.ply").string();
  WriteLandmarkPly(path, {});
  EXPECT_TRUE(ReadLandmarkPly(path).empty());
}

TEST(LandmarkPly, ReadsAsciiWithDoublesAndExtraProperties) {
  const auto path = (test::ScratchDir() / "ascii.ply").string();
  std::ofstream(path) << "ply\nformat ascii 1.0\ncomment from another tool\nelement vertex 2\n"
                         "property double x\nproperty double y\nproperty double z\nproperty float nx\n"
                         "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                         "element face 0\nproperty list uchar int vertex_indices\nend_header\n"
                         "1.5 2 3 0.1 1 2 3\n-1 -2 -3.25 0 200 100 50\n";
  const auto p = ReadLandmarkPly(path);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[1].p_W, Vec3(-1, -2, -3.25));
  EXPECT_EQ(p[1].r, 200);
  EXPECT_EQ(p[1].b, 50);
}

TEST(LandmarkPly, DamagedFilesAreRefusedNamingTheProblem) {
  const auto dir = test::ScratchDir();
  const auto good = (dir / "good.ply").string();
  WriteLandmarkPly(good, SomePoints());
  std::ifstream in(good, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto truncated = (dir / "truncated.ply").string();
  std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() - 7);
  EXPECT_NE(test::ErrorOf<DataError>([&] { ReadLandmarkPly(truncated); }).find("truncated at vertex 3 of 4"),
            std::string::npos);
  const auto big_endian = (dir / "be.ply").string();
  std::ofstream(big_endian) << "ply\nformat binary_big_endian 1.0\nelement vertex 0\nend_header\n";
  EXPECT_NE(test::ErrorOf<DataError>([&] { ReadLandmarkPly(big_endian); }).find("not supported"), std::string::npos);
  const auto not_ply = (dir / "not.ply").string();
  std::ofstream(not_ply) << "hello\n";
  EXPECT_NE(test::ErrorOf<DataError>([&] { ReadLandmarkPly(not_ply); }).find("not a PLY file"), std::string::npos);
  const auto no_xyz = (dir / "noxyz.ply").string();
  std::ofstream(no_xyz) << "ply\nformat ascii 1.0\nelement vertex 1\nproperty float a\nend_header\n1\n";
  EXPECT_NE(test::ErrorOf<DataError>([&] { ReadLandmarkPly(no_xyz); }).find("no x, y, z"), std::string::npos);
  EXPECT_THROW(ReadLandmarkPly((dir / "missing.ply").string()), DataError);
}

}  // namespace
}  // namespace dkvins::io
