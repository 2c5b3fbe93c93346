// pipeline/calibration_scales: a config that leaves estimator.focal_px / frontend.ransac_focal_px
// out takes cam0's focal length at the image centre (checked against each model's closed form);
// one that sets them keeps them.
#include "pipeline/calibration_scales.h"

#include <gtest/gtest.h>

#include "sim/sim_cameras.h"
#include "support/test_paths.h"

namespace dkvins::pipeline {
namespace {

TEST(CalibrationScales, FocalLengthAtCentreOfEveryModelMatchesItsClosedForm) {
  for (sim::SimCamera c : {sim::SimCamera::kRadtan, sim::SimCamera::kKannalaBrandt, sim::SimCamera::kDoubleSphere,
                           sim::SimCamera::kExtendedUnified}) {
    const std::vector<CameraCalibration> rig = sim::SimStereoRig(c);
    const CameraIntrinsics& k = rig[0].camera.intrinsics();
    // On the axis radtan and Kannala-Brandt distort nothing to first order and EUCM's d equals z:
    // f = fx; the double sphere divides by 1 + xi (its denominator is (1 + xi) z there).
    const double scale = c == sim::SimCamera::kDoubleSphere ? 1.0 / (1.0 + k.coeffs[0]) : 1.0;
    EXPECT_NEAR(FocalLengthAtCentre(Camera(k)), 0.5 * (k.fx + k.fy) * scale, 1e-6) << sim::ToString(c);
  }
  // TUM-VI's lens in the double sphere model: ~190 px at the centre, as its Kannala-Brandt fx.
  EXPECT_NEAR(FocalLengthAtCentre(sim::SimStereoRig(sim::SimCamera::kDoubleSphere)[0].camera), 190.7, 0.5);
}

TEST(CalibrationScales, UnsetScalesComeFromCam0AndSetOnesStay) {
  const std::vector<CameraCalibration> fisheye = sim::SimStereoRig(sim::SimCamera::kKannalaBrandt);
  SystemConfig euroc = SystemConfig::LoadFile((test::SourceDir() / "configs/euroc/stereo_imu.yaml").string());
  EXPECT_TRUE(euroc.focal_px_from_calibration);
  EXPECT_TRUE(euroc.ransac_focal_px_from_calibration);
  const std::string said = ApplyCalibrationScales(&euroc, fisheye);
  EXPECT_NEAR(euroc.estimator.focal_px, 190.7, 0.5);
  EXPECT_EQ(euroc.frontend.ransac_focal_px, euroc.estimator.focal_px);
  EXPECT_NE(said.find("estimator.focal_px and frontend.ransac_focal_px 191.0 px"), std::string::npos) << said;

  SystemConfig set = SystemConfig::LoadFile((test::SourceDir() / "configs/sim/stereo_imu_fisheye.yaml").string());
  EXPECT_FALSE(set.focal_px_from_calibration);
  EXPECT_EQ(ApplyCalibrationScales(&set, sim::SimStereoRig(sim::SimCamera::kRadtan)), "");
  EXPECT_EQ(set.estimator.focal_px, 190.0);
  EXPECT_EQ(set.frontend.ransac_focal_px, 190.0);

  // The TUM-VI and UZH-FPV configs leave both to the calibration.
  for (const char* f : {"configs/tumvi/stereo_imu.yaml", "configs/tumvi/mono_imu.yaml", "configs/uzhfpv/stereo_imu.yaml"}) {
    const SystemConfig c = SystemConfig::LoadFile((test::SourceDir() / f).string());
    EXPECT_TRUE(c.focal_px_from_calibration && c.ransac_focal_px_from_calibration) << f;
  }

  SystemConfig in_code;  // not loaded from a file: the options as given
  EXPECT_EQ(ApplyCalibrationScales(&in_code, fisheye), "");
  EXPECT_EQ(in_code.estimator.focal_px, 460.0);
}

}  // namespace
}  // namespace dkvins::pipeline
