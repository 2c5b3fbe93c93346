// The excitation test that releases the extrinsics (issue 18), on synthetic rotations.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "backend/online_calibration.h"
#include "core/lie.h"

namespace dkvins::backend {
namespace {

TEST(OnlineCalibration, SecondAxisRotationSeesTwoAxesButNotOne) {
  std::vector<Mat3> yaw_only, two_axes;
  for (int k = 0; k < 10; ++k) {
    const double a = 0.05 * k;
    yaw_only.push_back(so3::Exp(Vec3(0, 0, a)));
    two_axes.push_back(so3::Exp(Vec3(0.5 * a * std::sin(k), 0, a)));
  }
  EXPECT_LT(SecondAxisRotationDeg(yaw_only), 1e-6);
  EXPECT_GT(SecondAxisRotationDeg(two_axes), 2.0);
  EXPECT_EQ(SecondAxisRotationDeg({Mat3::Identity()}), 0.0);
}

}  // namespace
}  // namespace dkvins::backend
