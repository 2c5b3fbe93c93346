// 3DGS PLY layout: header property order, round trip, damaged files rejected with the reason.
#include "map/ply.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "map/rasterizer.h"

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

// A degree-d map: f_rest_0 .. f_rest_{3K-1} between f_dc_2 and opacity, channel-major; the set
// read back renders as the written one (to float precision), grey or RGB.
void ExpectShRoundTripRendersTheSame(int channels, int degree) {
  GaussianSet set;
  set.channels = channels;
  set.sh_degree = degree;
  for (int i = 0; i < 10; ++i) {
    Gaussian g = MakeGaussian(Vec3(0.1 * i - 0.45, 0.05 * i - 0.2, 1.5), 0.05, 0.7, 0.3 + 0.04 * i);
    g.p[kColour + 1] = 0.5;
    g.sh_rest.resize(set.RestStride());
    for (size_t k = 0; k < g.sh_rest.size(); ++k) g.sh_rest[k] = 0.1 * std::cos(1.3 * k + i);
    set.gaussians.push_back(g);
  }
  const std::string path = TempPath("sh" + std::to_string(channels) + std::to_string(degree) + ".ply");
  WritePly(path, set);
  std::ifstream in(path, std::ios::binary);
  std::string line, props;
  while (std::getline(in, line) && line != "end_header")
    if (line.rfind("property float ", 0) == 0) props += line.substr(15) + " ";
  const int K = ShRestPerChannel(degree);
  EXPECT_NE(props.find("f_dc_2 f_rest_0 f_rest_1"), std::string::npos) << props;
  EXPECT_NE(props.find("f_rest_" + std::to_string(3 * K - 1) + " opacity"), std::string::npos) << props;
  const GaussianSet back = ReadPly(path);
  EXPECT_EQ(back.sh_degree, degree);
  EXPECT_EQ(back.channels, channels);
  ASSERT_EQ(back.size(), set.size());
  for (size_t i = 0; i < set.size(); ++i) {
    ASSERT_EQ(back.gaussians[i].sh_rest.size(), set.gaussians[i].sh_rest.size());
    for (size_t k = 0; k < set.gaussians[i].sh_rest.size(); ++k)
      EXPECT_NEAR(back.gaussians[i].sh_rest[k], set.gaussians[i].sh_rest[k], 1e-7);
  }
  View v;
  v.pinhole = {40, 40, 23.5, 15.5, 48, 32};
  v.T_C_W = SE3(Quat(Eigen::AngleAxisd(0.2, Vec3::UnitY())), Vec3(0.1, 0, 0));
  const Image a = Render(set, v, RasterOptions{}).image, b = Render(back, v, RasterOptions{}).image;
  double max_diff = 0;
  for (size_t i = 0; i < a.data.size(); ++i) max_diff = std::max(max_diff, std::abs(a.data[i] - b.data[i]));
  EXPECT_LT(max_diff, 1e-5) << channels << " channels, degree " << degree;
}

TEST(MapPly, ShDegreeRoundTripRendersTheSameRgbDegree2) { ExpectShRoundTripRendersTheSame(3, 2); }
TEST(MapPly, ShDegreeRoundTripRendersTheSameGreyDegree3) { ExpectShRoundTripRendersTheSame(1, 3); }
TEST(MapPly, ShDegreeRoundTripRendersTheSameRgbDegree1) { ExpectShRoundTripRendersTheSame(3, 1); }

TEST(MapPly, FRestCountThatIsNoShDegreeIsRejected) {
  const std::string path = TempPath("rest10.ply");
  {
    std::ofstream out(path, std::ios::binary);
    out << "ply\nformat binary_little_endian 1.0\nelement vertex 1\n";
    for (const char* p : {"x", "y", "z", "f_dc_0", "f_dc_1", "f_dc_2"}) out << "property float " << p << "\n";
    for (int k = 0; k < 10; ++k) out << "property float f_rest_" << k << "\n";
    for (const char* p : {"opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"})
      out << "property float " << p << "\n";
    out << "end_header\n";
    const std::vector<float> row(24, 0.f);
    out.write(reinterpret_cast<const char*>(row.data()), std::streamsize(row.size() * sizeof(float)));
  }
  try {
    ReadPly(path);
    FAIL() << "no error";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("10 f_rest properties"), std::string::npos) << e.what();
  }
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
