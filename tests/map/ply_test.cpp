// 3DGS PLY layout: header property order, round trip, damaged files rejected with the reason.
#include "map/ply.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/error.h"

namespace dkvins::map {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("dkvins_map_" + name)).string();
}

TEST(MapPly, HeaderHasTheStandardPropertiesInOrder) {
  GaussianSet set;
  set.gaussians.push_back(MakeGaussian(Vec3(1, 2, 3), 0.1, 0.5, 0.7));
  const std::string path = TempPath("header.ply");
  WritePly(path, set);
  std::ifstream in(path, std::ios::binary);
  std::string line, props;
  while (std::getline(in, line) && line != "end_header")
    if (line.rfind("property float ", 0) == 0) props += line.substr(15) + " ";
  EXPECT_EQ(props, "x y z nx ny nz f_dc_0 f_dc_1 f_dc_2 opacity scale_0 scale_1 scale_2 rot_0 rot_1 rot_2 rot_3 ");
  EXPECT_EQ(std::filesystem::file_size(path), in.tellg() + std::streamoff(17 * 4));
}

TEST(MapPly, RoundTripKeepsParametersToFloatPrecision) {
  GaussianSet set;
  set.channels = 3;
  Gaussian g = MakeGaussian(Vec3(0.5, -1.25, 4), 0.03, 0.3, 0.2);
  g.p[kColour + 1] = 0.6;
  g.p[kLogScale + 2] = std::log(0.2);
  g.set_rotation(Quat(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized())));
  set.gaussians.push_back(g);
  const std::string path = TempPath("roundtrip.ply");
  WritePly(path, set);
  const GaussianSet back = ReadPly(path);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back.channels, 3);
  for (int k = 0; k < kNumParams; ++k) EXPECT_NEAR(back.gaussians[0].p[k], g.p[k], 1e-6) << "parameter " << k;
}

TEST(MapPly, TruncatedOrForeignFilesAreRejectedWithTheReason) {
  GaussianSet set;
  for (int i = 0; i < 3; ++i) set.gaussians.push_back(MakeGaussian(Vec3(i, 0, 1), 0.1, 0.5, 0.5));
  const std::string path = TempPath("trunc.ply");
  WritePly(path, set);
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 10);
  try {
    ReadPly(path);
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("truncated after 2 of 3"), std::string::npos) << e.what();
  }
  const std::string other = TempPath("other.ply");
  std::ofstream(other) << "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n";
  EXPECT_THROW(ReadPly(other), DataError);
  EXPECT_THROW(ReadPly(TempPath("does_not_exist.ply")), DataError);
}

}  // namespace
}  // namespace dkvins::map
