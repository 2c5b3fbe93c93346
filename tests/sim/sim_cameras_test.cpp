// sim/sim_cameras: the simulator's rigs per lens model, written as sensor.yaml files that the
// EuRoC reader reads back exactly, and fisheye images rendered past 90 deg.
#include "sim/sim_cameras.h"

#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "io/euroc_dataset.h"
#include "sim/euroc_writer.h"
#include "support/test_paths.h"

namespace dkvins::sim {
namespace {
namespace fs = std::filesystem;

TEST(SimCameras, NamesParseAndUnknownOnesAreRefused) {
  for (auto c : {SimCamera::kRadtan, SimCamera::kKannalaBrandt, SimCamera::kDoubleSphere, SimCamera::kExtendedUnified})
    EXPECT_EQ(ParseSimCamera(ToString(c)), c);
  EXPECT_THROW(ParseSimCamera("omni"), ConfigError);
}

TEST(SimCameras, FisheyeRigsAreTumVi512WithEurocExtrinsics) {
  const auto euroc = SimStereoRig(SimCamera::kRadtan);
  EXPECT_EQ(euroc[0].camera.width(), 752);
  const struct {
    SimCamera c;
    DistortionModel m;
  } cases[] = {{SimCamera::kKannalaBrandt, DistortionModel::kEquidistant},
               {SimCamera::kDoubleSphere, DistortionModel::kDoubleSphere},
               {SimCamera::kExtendedUnified, DistortionModel::kExtendedUnified}};
  for (const auto& k : cases) {
    const auto rig = SimStereoRig(k.c);
    ASSERT_EQ(rig.size(), 2u);
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(rig[i].camera.intrinsics().distortion, k.m);
      EXPECT_EQ(rig[i].camera.width(), 512);
      EXPECT_EQ(rig[i].camera.height(), 512);
      EXPECT_LT(rig[i].T_B_C.Minus(euroc[i].T_B_C).norm(), 1e-15);
      // The image corner sees past 90 deg (TUM-VI's ~190 deg diagonal field of view).
      Vec3 b;
      ASSERT_TRUE(rig[i].camera.Unproject(Vec2(0, 0), &b)) << ToString(k.c);
      EXPECT_LT(b.z(), 0.05) << ToString(k.c);
    }
  }
}

TEST(SimCameras, WrittenSensorYamlReadsBackAndFisheyeCornersAreRendered) {
  const fs::path dir = test::ScratchDir();
  for (auto c : {SimCamera::kDoubleSphere, SimCamera::kExtendedUnified, SimCamera::kKannalaBrandt}) {
    SimOptions o;
    o.duration_s = 0.2;
    o.static_s = 0.1;
    o.blend_s = 0.05;
    o.threads = 2;
    o.progress = false;
    o.camera = c;
    const fs::path out = dir / ToString(c);
    WriteEurocSequence(o, out.string());
    const io::EurocDataset ds = io::EurocDataset::Open(out.string());
    ASSERT_EQ(ds.cameras().size(), 2u);
    const auto rig = SimStereoRig(c);
    for (int i = 0; i < 2; ++i) {
      // The simulator's sensor.yaml keeps 12 significant digits.
      const CameraIntrinsics &a = ds.cameras()[i].camera.intrinsics(), &b = rig[i].camera.intrinsics();
      EXPECT_EQ(a.distortion, b.distortion);
      EXPECT_EQ(a.width, b.width);
      ASSERT_EQ(a.coeffs.size(), b.coeffs.size());
      EXPECT_NEAR(a.fx, b.fx, 1e-9);
      EXPECT_NEAR(a.cy, b.cy, 1e-9);
      for (size_t j = 0; j < a.coeffs.size(); ++j) EXPECT_NEAR(a.coeffs[j], b.coeffs[j], 1e-10) << ToString(c);
    }
    const cv::Mat img = cv::imread(ds.frames()[0].left_path, cv::IMREAD_GRAYSCALE);
    ASSERT_EQ(img.cols, 512);
    ASSERT_EQ(img.rows, 512);
    // The room fills the whole field of view: the corner pixels (rays beyond 90 deg) are lit.
    const cv::Mat corner = img(cv::Rect(0, 0, 12, 12));
    EXPECT_GT(cv::countNonZero(corner), 100) << ToString(c);
  }
}

}  // namespace
}  // namespace dkvins::sim
