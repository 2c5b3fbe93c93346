// Parity with evo's rotation parts (`evo_ape/evo_rpe ... -r angle_deg`) on the reference inputs
// of ../shared/data/eval_reference, like evo_parity_test.cpp for the translation parts. The
// expected values come from tools/evo_reference.py (independent numpy implementation; its
// rotation angle is atan2(|vee(R - R^T)|/2, (tr R - 1)/2) of the error matrix, the C++ uses the
// quaternion): each case names the command, run from the repository root, that printed them.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "io/trajectory_io.h"
#include "support/test_paths.h"

namespace dkvins::eval {
namespace {

struct RotationCase {
  const char* name;
  const char* est;  // relative to ../shared/data
  const char* gt;
  Alignment alignment;
  double rpe_delta;
  RpeUnit rpe_unit;
  ErrorStats ape_deg;  // rmse, mean, median, std, min, max, sse, count
  ErrorStats rpe_deg;
};

// clang-format off
const RotationCase kCases[] = {
    // /usr/bin/python3 tools/evo_reference.py ../shared/data/eval_reference/V102.txt ../shared/data/eval_reference/V102_groundtruth.csv --align se3 --delta 1 --delta-unit f
    {"V102_se3", "eval_reference/V102.txt", "eval_reference/V102_groundtruth.csv", Alignment::kSE3, 1, RpeUnit::kFrames,
     {2.7167713602780577, 2.308505340843741, 1.95471239116233, 1.432358096051058, 0.22106336571875368, 9.911251434936862, 5889.915605973616, 798},
     {0.3576155948859284, 0.0898756007484388, 0.03303003251208428, 0.34613767505968446, 0.0030677466329201925, 4.93915496025469, 101.92746422337633, 797}},
    // /usr/bin/python3 tools/evo_reference.py ../shared/data/eval_reference/V102.txt ../shared/data/eval_reference/V102_groundtruth.csv --align none --delta 1 --delta-unit f
    {"V102_none", "eval_reference/V102.txt", "eval_reference/V102_groundtruth.csv", Alignment::kNone, 1, RpeUnit::kFrames,
     {27.815578896381005, 27.728002363522084, 28.24086612530262, 2.2055190475962676, 17.668820977191327, 31.15317284756445, 617417.7306139555, 798},
     {0.35761559488592837, 0.08987560074843882, 0.03303003251208491, 0.34613767505968446, 0.0030677466329216046, 4.93915496025469, 101.92746422337632, 797}},
    // /usr/bin/python3 tools/evo_reference.py ../shared/data/eval_reference/laptop_vio_stereo_MH_01.txt ../shared/data/euroc_groundtruth/MH_01_easy.txt --align sim3 --delta 2 --delta-unit m
    {"MH01_stereo_sim3_rpe2m", "eval_reference/laptop_vio_stereo_MH_01.txt", "euroc_groundtruth/MH_01_easy.txt", Alignment::kSim3, 2, RpeUnit::kMeters,
     {1.5201814441252575, 1.4916551548512775, 1.4277493435965911, 0.2931152027247392, 0.9236520367295241, 2.5955509266310983, 8407.242004702297, 3638},
     {0.32112670870375043, 0.28042911844685614, 0.25531714330970645, 0.15646684175895698, 0.06854119500773212, 0.6909849972393035, 4.021772158673232, 39}},
    // /usr/bin/python3 tools/evo_reference.py ../shared/data/eval_reference/laptop_vio_mono_MH_05.txt ../shared/data/euroc_groundtruth/MH_05_difficult.txt --align se3 --delta 1 --delta-unit f
    {"MH05_mono_se3", "eval_reference/laptop_vio_mono_MH_05.txt", "euroc_groundtruth/MH_05_difficult.txt", Alignment::kSE3, 1, RpeUnit::kFrames,
     {1.2450796469125787, 1.107725409059018, 0.9073676143280203, 0.5684784475078916, 0.06879021108056198, 4.01208147101757, 3435.2948929775885, 2216},
     {0.057732979419516495, 0.03420694242449509, 0.019800356563837704, 0.04650787032988712, 0.000982470191143557, 1.1849794260839106, 7.382809661529309, 2215}},
};
// clang-format on

void ExpectNear(const ErrorStats& got, const ErrorStats& want, const std::string& what) {
  auto rel = [](double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); };
  EXPECT_EQ(got.count, want.count) << what;
  for (auto [g, w, n] : {std::tuple{got.rmse, want.rmse, "rmse"}, {got.mean, want.mean, "mean"},
                         {got.median, want.median, "median"}, {got.std, want.std, "std"}, {got.min, want.min, "min"},
                         {got.max, want.max, "max"}, {got.sse, want.sse, "sse"}})
    EXPECT_LT(rel(g, w), 1e-6) << what << " " << n << " " << g << " vs " << w;
}

class EvoRotationParity : public ::testing::TestWithParam<RotationCase> {};

TEST_P(EvoRotationParity, MatchesReferenceImplementation) {
  DKVINS_REQUIRE_SHARED("data/eval_reference");
  DKVINS_REQUIRE_SHARED("data/euroc_groundtruth");
  const RotationCase& c = GetParam();
  const auto data = test::SharedDir() / "data";
  const Trajectory est = io::ReadTrajectoryAuto((data / c.est).string());
  const Trajectory gt = io::ReadTrajectoryAuto((data / c.gt).string());
  EvalOptions opt;
  opt.alignment = c.alignment;
  opt.rpe_delta = c.rpe_delta;
  opt.rpe_unit = c.rpe_unit;
  const EvalResult r = Evaluate(est, gt, opt);
  ExpectNear(r.ate.rot_stats, c.ape_deg, std::string(c.name) + " APE rotation");
  ExpectNear(r.rpe.rot_stats, c.rpe_deg, std::string(c.name) + " RPE rotation");
}

INSTANTIATE_TEST_SUITE_P(EvalReference, EvoRotationParity, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<RotationCase>& i) { return std::string(i.param.name); });

TEST(RotationAngle, SmallAndLargeAnglesAreExact) {
  EXPECT_NEAR(RotationAngleDeg(Quat(Eigen::AngleAxisd(1e-7, Vec3::UnitZ()))), 1e-7 * 180 / M_PI, 1e-20);
  EXPECT_NEAR(RotationAngleDeg(Quat(Eigen::AngleAxisd(179.0 * M_PI / 180, Vec3::UnitX()))), 179.0, 1e-9);
  // q and -q are the same rotation.
  const Quat q(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()));
  EXPECT_NEAR(RotationAngleDeg(Quat(-q.w(), -q.x(), -q.y(), -q.z())), 0.3 * 180 / M_PI, 1e-12);
}

}  // namespace
}  // namespace dkvins::eval
