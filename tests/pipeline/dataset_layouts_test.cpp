// pipeline/frame_source on the TUM-VI and UZH-FPV layouts: a simulated sequence written in each
// layout (sim/layout_writers.h) opens with the calibration the folder ships, and gives the same
// calibration, frames, images, IMU and ground truth as the EuRoC layout of the same options; the
// real TUM-VI and UZH-FPV Kalibr files are used as the folder's calibration; a UZH-FPV folder
// without one is a clear error.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "core/error.h"
#include "io/dataset_layout.h"
#include "io/trajectory_io.h"
#include "pipeline/bag_frame_source.h"
#include "pipeline/frame_source.h"
#include "sim/layout_writers.h"
#include "support/error_text.h"
#include "support/shared_product.h"
#include "support/test_paths.h"

namespace dkvins::pipeline {
namespace {
namespace fs = std::filesystem;

sim::SimOptions ShortSequence() {
  sim::SimOptions o;
  o.camera = sim::SimCamera::kDoubleSphere;
  o.duration_s = 3.0;  // the shortest the simulator writes (static_s + blend_s = 2.5 s)
  o.camera_rate_hz = 5.0;  // 16 frames: rendering is what takes time here
  o.progress = false;
  return o;
}

// The three layouts of one simulated sequence, written once for all test processes of this binary.
fs::path Sequences() {
  return test::SharedProduct("dataset_layouts", "ds_3s_5hz", [](const fs::path& d) {
    for (sim::SimLayout l : {sim::SimLayout::kEuroc, sim::SimLayout::kTumvi, sim::SimLayout::kUzhfpv})
      sim::WriteSimSequence(ShortSequence(), l, (d / sim::ToString(l)).string());
  });
}

const pipeline::EurocFrameSource& AsImages(const pipeline::FrameSource& s) {
  return dynamic_cast<const pipeline::EurocFrameSource&>(s);
}

void ExpectSameSequence(const std::string& layout) {
  const auto ref = pipeline::OpenFrameSource((Sequences() / "euroc").string());
  const auto src = pipeline::OpenFrameSource((Sequences() / layout).string());
  const io::EurocDataset& a = AsImages(*ref).dataset();
  const io::EurocDataset& b = AsImages(*src).dataset();
  ASSERT_EQ(b.cameras().size(), 2u);
  for (size_t c = 0; c < 2; ++c) {
    const CameraIntrinsics& ka = a.cameras()[c].camera.intrinsics();
    const CameraIntrinsics& kb = b.cameras()[c].camera.intrinsics();
    EXPECT_EQ(kb.distortion, DistortionModel::kDoubleSphere);
    EXPECT_NEAR(kb.fx, ka.fx, 1e-9);
    EXPECT_NEAR(kb.coeffs[0], ka.coeffs[0], 1e-11);
    EXPECT_NEAR((b.cameras()[c].T_B_C.Matrix() - a.cameras()[c].T_B_C.Matrix()).norm(), 0.0, 1e-10);
  }
  EXPECT_DOUBLE_EQ(b.imu_noise().gyro_noise_density, a.imu_noise().gyro_noise_density);
  EXPECT_DOUBLE_EQ(b.imu_noise().rate_hz, a.imu_noise().rate_hz);
  ASSERT_EQ(b.frames().size(), a.frames().size());
  EXPECT_EQ(b.NumStereoPairs(), a.NumStereoPairs());
  EXPECT_EQ(b.frames().back().t, a.frames().back().t);
  ASSERT_EQ(b.imu().size(), a.imu().size());
  EXPECT_EQ(b.imu()[7].t, a.imu()[7].t);
  EXPECT_EQ(b.imu()[7].accel, a.imu()[7].accel);  // 17 significant digits round-trip exactly
  ASSERT_EQ(b.ground_truth().size(), a.ground_truth().size());
  EXPECT_NEAR((b.ground_truth()[9].T_W_B.t() - a.ground_truth()[9].T_W_B.t()).norm(), 0.0, 1e-15);
  cv::Mat la, ra, lb, rb;
  ASSERT_TRUE(a.LoadImages(a.frames()[3], &la, &ra));
  ASSERT_TRUE(b.LoadImages(b.frames()[3], &lb, &rb));
  EXPECT_EQ(cv::norm(la, lb, cv::NORM_INF), 0.0) << layout << ": left images differ";
  EXPECT_EQ(cv::norm(ra, rb, cv::NORM_INF), 0.0) << layout << ": right images differ";
  EXPECT_EQ(io::ToString(io::DetectDatasetLayout((Sequences() / layout).string())), layout);
}

TEST(DatasetLayouts, TumviFolderReadsLikeTheEurocFolderWithItsDsoCalibration) { ExpectSameSequence("tumvi"); }

TEST(DatasetLayouts, UzhfpvFolderReadsLikeTheEurocFolderWithItsKalibrFiles) { ExpectSameSequence("uzhfpv"); }

TEST(DatasetLayouts, GroundTruthOfEveryLayoutIsReadByEval) {
  const Trajectory ref = io::ReadTrajectoryAuto((Sequences() / "euroc/mav0/state_groundtruth_estimate0/data.csv").string());
  for (const char* gt : {"tumvi/mav0/mocap0/data.csv", "uzhfpv/groundtruth.txt"}) {
    const Trajectory t = io::ReadTrajectoryAuto((Sequences() / gt).string());
    ASSERT_EQ(t.size(), ref.size()) << gt;
    EXPECT_EQ(t.back().t, ref.back().t) << gt;
    EXPECT_NEAR((t.back().T_W_B.t() - ref.back().T_W_B.t()).norm(), 0.0, 1e-15) << gt;
  }
}

TEST(DatasetLayouts, UzhfpvWithoutCalibrationSaysWhatToPass) {
  const fs::path dir = test::ScratchDir();
  fs::copy(Sequences() / "uzhfpv", dir, fs::copy_options::recursive);
  fs::remove(dir / "camchain-imucam-sim.yaml");
  const std::string err = test::ErrorOf<ConfigError>([&] { pipeline::OpenFrameSource(dir.string()); });
  EXPECT_NE(err.find("carries no calibration: pass --calib camchain.yaml --imu imu.yaml"), std::string::npos) << err;
}

TEST(DatasetLayouts, RealTumviKalibrFilesAsTheFoldersDsoCalibration) {
  DKVINS_REQUIRE_SHARED("data/calibrations/tumvi_512/camchain.yaml");
  const fs::path dir = test::ScratchDir();
  fs::copy(Sequences() / "tumvi", dir, fs::copy_options::recursive);
  const fs::path cal = test::SharedDir() / "data/calibrations/tumvi_512";
  fs::copy_file(cal / "camchain.yaml", dir / "dso/camchain.yaml", fs::copy_options::overwrite_existing);
  fs::copy_file(cal / "imu.yaml", dir / "dso/imu_config.yaml", fs::copy_options::overwrite_existing);
  const auto src = pipeline::OpenFrameSource(dir.string());
  ASSERT_EQ(src->cameras().size(), 2u);
  const CameraIntrinsics& k = src->cameras()[1].camera.intrinsics();
  EXPECT_EQ(k.distortion, DistortionModel::kEquidistant);
  EXPECT_DOUBLE_EQ(k.fx, 190.44236969414825);
  EXPECT_DOUBLE_EQ(src->imu_noise().accel_noise_density, 0.0028);
}

TEST(DatasetLayouts, RealUzhfpvKalibrFilesWithCalibShiftTheImageStamps) {
  DKVINS_REQUIRE_SHARED("data/calibrations/uzhfpv_indoor/camchain.yaml");
  const fs::path cal = test::SharedDir() / "data/calibrations/uzhfpv_indoor";
  pipeline::BagSourceOptions bag;
  bag.calib = (cal / "camchain.yaml").string();
  bag.imu_calib = (cal / "imu.yaml").string();
  const auto src = pipeline::OpenFrameSource((Sequences() / "uzhfpv").string(), bag);
  const io::EurocDataset& ds = AsImages(*src).dataset();
  const auto ref = pipeline::OpenFrameSource((Sequences() / "euroc").string());
  // timeshift_cam_imu of cam0: -0.016684572091862235 s, t_imu = t_cam + shift.
  EXPECT_EQ(ds.frames()[0].t, AsImages(*ref).dataset().frames()[0].t - 16684572);
  EXPECT_EQ(ds.cameras()[0].camera.intrinsics().width, 640);
}

}  // namespace
}  // namespace dkvins::pipeline
