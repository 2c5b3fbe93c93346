// End to end on the TUM-VI and UZH-FPV layouts (issue 19): a 10 s simulated `easy` sequence
// (seed 1) written by `dkvins sim --layout tumvi|uzhfpv` with TUM-VI's 512x512 fisheye, read back
// with the calibration the folder ships, stereo+IMU VIO (--deterministic), ATE against the
// layout's own ground truth file; the target is the pinhole (EuRoC 752x480) run of the same
// trajectory in the EuRoC layout times 1.5 (configs as `dkvins run` applies them: pixel scales the
// config leaves out from the calibration). Table of every layout x model: README ("Run a TUM-VI
// or UZH-FPV folder"), scripts/bench_layouts.sh.
#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "io/trajectory_io.h"
#include "pipeline/calibration_scales.h"
#include "pipeline/frame_source.h"
#include "pipeline/system_config.h"
#include "pipeline/vio_runner.h"
#include "sim/layout_writers.h"
#include "support/shared_product.h"
#include "support/test_paths.h"

namespace dkvins::pipeline {
namespace {
namespace fs = std::filesystem;

// Simulates the sequence in `layout`, runs `config` on it into DIR/out; returns DIR.
fs::path SimulateAndRun(sim::SimLayout layout, sim::SimCamera camera, const std::string& config) {
  const std::string name = sim::ToString(layout) + "_" + sim::ToString(camera) + "_easy10s_seed1";
  return test::SharedProduct("vio_dataset_layouts", name, [&](const fs::path& dir) {
    sim::SimOptions o;
    o.trajectory = sim::TrajectoryKind::kEasy;
    o.duration_s = 10.0;
    o.seed = 1;
    o.camera = camera;
    o.progress = false;
    sim::WriteSimSequence(o, layout, (dir / "seq").string());
    auto source = pipeline::OpenFrameSource((dir / "seq").string());
    pipeline::RunOptions ro;
    ro.deterministic = true;
    ro.out_dir = (dir / "out").string();
    // Scales the config leaves out come from the calibration (in RunVio, as for `dkvins run`).
    pipeline::RunVio(*source, pipeline::SystemConfig::LoadFile((test::SourceDir() / config).string()), ro);
  });
}

double Ate(const fs::path& dir, const std::string& gt) {
  const Trajectory est = io::ReadTumTrajectory((dir / "out/trajectory.tum").string());
  const eval::AteResult a = eval::ComputeAte(est, io::ReadTrajectoryAuto((dir / "seq" / gt).string()), eval::EvalOptions{});
  EXPECT_GE(a.stats.count, 195);  // 201 frames; the first few before initialization
  return a.stats.rmse;
}

double PinholeEurocAte() {
  static const double ate = Ate(SimulateAndRun(sim::SimLayout::kEuroc, sim::SimCamera::kRadtan, "configs/euroc/stereo_imu.yaml"),
                                "mav0/state_groundtruth_estimate0/data.csv");
  return ate;
}

// The target is 1.5x the pinhole run; measured (Release) tumvi kb4 0.77x and uzhfpv eucm
// 0.73x, before the lens whitening and the ray-cone detection (60 deg, one focal length for every
// residual) 1.21x and 1.34x: the bound below holds the gain.
constexpr double kMeasuredRatioBound = 1.0;

void ExpectWithinTargetOfPinhole(sim::SimLayout layout, sim::SimCamera camera, const std::string& gt) {
  const double pinhole = PinholeEurocAte();
  const double ate = Ate(SimulateAndRun(layout, camera, "configs/sim/stereo_imu_fisheye.yaml"), gt);
  std::cout << sim::ToString(layout) << " " << sim::ToString(camera) << ": ATE " << ate << " m, pinhole EuRoC " << pinhole
            << " m, ratio " << ate / pinhole << "\n";
  EXPECT_LT(ate, 1.5 * pinhole);
  EXPECT_LT(ate, kMeasuredRatioBound * pinhole);
}

TEST(VioDatasetLayouts, TumviLayoutKannalaBrandtWithin1p5xOfPinholeEuroc) {
  ExpectWithinTargetOfPinhole(sim::SimLayout::kTumvi, sim::SimCamera::kKannalaBrandt, "mav0/mocap0/data.csv");
}

TEST(VioDatasetLayouts, UzhfpvLayoutExtendedUnifiedWithin1p5xOfPinholeEuroc) {
  ExpectWithinTargetOfPinhole(sim::SimLayout::kUzhfpv, sim::SimCamera::kExtendedUnified, "groundtruth.txt");
}

}  // namespace
}  // namespace dkvins::pipeline
