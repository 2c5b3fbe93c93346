// The square-root information of an observation (backend/observation_whitening.h): a single
// focal / sigma for pinhole lenses, the lens's local d uv / d xy over sigma for fisheye ones, so
// that the whitened normalized residual is the pixel error over sigma everywhere in the image.
#include "backend/observation_whitening.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "sim/sim_cameras.h"

namespace dkvins::backend {
namespace {

constexpr double kFocal = 190.0, kSigma = 1.5;

// Normalized coordinates of a ray theta off the optical axis at azimuth phi.
Vec2 RayAt(double theta_deg, double phi_deg) {
  const double t = std::tan(theta_deg * M_PI / 180.0), p = phi_deg * M_PI / 180.0;
  return t * Vec2(std::cos(p), std::sin(p));
}

Vec2 Pixel(const Camera& cam, const Vec2& xy) {
  Vec2 uv;
  EXPECT_TRUE(cam.DistortFromNormalized(xy, &uv));
  return uv;
}

TEST(ObservationWhitening, PinholeLensesKeepTheSingleFocalWeight) {
  const std::vector<CameraCalibration> rig = sim::SimStereoRig(sim::SimCamera::kRadtan);
  const ObservationWhitening w(rig, 460.0, kSigma, true);
  for (int c = 0; c < 2; ++c) {
    EXPECT_FALSE(w.PerObservation(c));
    EXPECT_EQ(w.At(c, Vec2(0.4, -0.3)), Mat2((460.0 / kSigma) * Mat2::Identity()));
    EXPECT_EQ(w.NormalizedError(c, Vec2(0.41, -0.3), Vec2(0.4, -0.3)), (Vec2(0.41, -0.3) - Vec2(0.4, -0.3)).norm());
  }
}

TEST(ObservationWhitening, OffForFisheyeKeepsTheSingleFocalWeight) {
  const ObservationWhitening w(sim::SimStereoRig(sim::SimCamera::kKannalaBrandt), kFocal, kSigma, false);
  EXPECT_FALSE(w.PerObservation(0));
  EXPECT_EQ(w.At(0, RayAt(60, 30)), Mat2((kFocal / kSigma) * Mat2::Identity()));
}

// Every fisheye model, rays 5..80 deg off the axis: |W d| is the pixel error over sigma of a
// small step d in the normalized plane (to first order; 1e-3 relative with a 1e-5 step).
TEST(ObservationWhitening, FisheyeWhitenedResidualIsThePixelErrorOverSigma) {
  for (sim::SimCamera model : {sim::SimCamera::kKannalaBrandt, sim::SimCamera::kDoubleSphere,
                               sim::SimCamera::kExtendedUnified}) {
    const std::vector<CameraCalibration> rig = sim::SimStereoRig(model);
    const ObservationWhitening w(rig, kFocal, kSigma, true);
    for (int c = 0; c < 2; ++c) {
      ASSERT_TRUE(w.PerObservation(c)) << sim::ToString(model);
      for (double theta : {5.0, 30.0, 60.0, 80.0})
        for (double phi : {0.0, 45.0, 200.0})
          for (const Vec2& dir : {Vec2(1, 0), Vec2(0.6, -0.8)}) {
            const Vec2 xy = RayAt(theta, phi);
            const Vec2 d = 1e-5 * std::max(1.0, xy.squaredNorm()) * dir;
            const double px = (Pixel(rig[c].camera, xy + d) - Pixel(rig[c].camera, xy)).norm();
            EXPECT_NEAR((w.At(c, xy) * d).norm(), px / kSigma, 1e-3 * px / kSigma)
                << sim::ToString(model) << " cam" << c << " theta " << theta << " phi " << phi;
            EXPECT_NEAR(w.NormalizedError(c, xy + d, xy), px / kFocal, 1e-3 * px / kFocal);
          }
    }
  }
}

// Equidistant (kb4): radially r_px = f theta against r_xy = tan theta, so W's radial gain falls
// as cos^2(theta): at 60 deg a quarter of the centre's (the single focal weight over-weights it
// 16x in information there).
TEST(ObservationWhitening, EquidistantRadialWeightFallsAsCosineSquared) {
  const std::vector<CameraCalibration> rig = sim::SimStereoRig(sim::SimCamera::kKannalaBrandt);
  const ObservationWhitening w(rig, kFocal, kSigma, true);
  const double centre = (w.At(0, Vec2(1e-6, 0)) * Vec2(1, 0)).norm();
  EXPECT_NEAR(centre, rig[0].camera.intrinsics().fx / kSigma, 0.01 * centre);
  const double radial60 = (w.At(0, RayAt(60, 0)) * Vec2(1, 0)).norm();
  EXPECT_NEAR(radial60 / centre, 0.25, 0.02);  // the kb4 coefficients bend it by < 2 %
}

TEST(ObservationWhitening, BadNoiseIsAConfigError) {
  EXPECT_THROW(ObservationWhitening(sim::SimStereoRig(sim::SimCamera::kDoubleSphere), kFocal, 0.0, true), ConfigError);
  EXPECT_THROW(ObservationWhitening(sim::SimStereoRig(sim::SimCamera::kDoubleSphere), -1.0, kSigma, true), ConfigError);
}

}  // namespace
}  // namespace dkvins::backend
