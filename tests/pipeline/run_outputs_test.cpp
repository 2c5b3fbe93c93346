// The optional outputs of a run (config output.state_csv, output.landmarks_ply) on a short
// feature-level simulation with known structure, for both back-ends: OUT/state.csv parses back
// with one row per trajectory pose (the same poses, readable as a trajectory by `dkvins eval`),
// standard deviations present; OUT/landmarks.ply holds the final map's points near the
// simulator's landmarks; asking for the outputs does not change the trajectory.
#include <algorithm>
#include <filesystem>

#include <gtest/gtest.h>

#include "core/sample_stats.h"
#include "eval/metrics.h"
#include "io/landmark_ply.h"
#include "io/trajectory_io.h"
#include "pipeline/vio_runner.h"
#include "sim/feature_sim.h"
#include "support/test_paths.h"

namespace dkvins::pipeline {
namespace {

const sim::FeatureSequence& Sequence() {
  static const sim::FeatureSequence s = [] {
    sim::SimOptions so;
    so.trajectory = sim::TrajectoryKind::kEasy;
    so.duration_s = 6.0;
    so.num_landmarks = 400;
    so.pixel_noise_sigma = 0.5;
    so.seed = 4;
    so.progress = false;
    return sim::SimulateFeatures(so);
  }();
  return s;
}

pipeline::RunResult RunOnSequence(const std::string& type, const std::string& out, bool outputs) {
  const auto& s = Sequence();
  pipeline::FeatureFrameSource source(s.frames, s.imu, s.cameras, s.noise);
  pipeline::SystemConfig config;
  config.estimator.type = type;
  config.output.state_csv = outputs;
  config.output.landmarks_ply = outputs;
  pipeline::RunOptions ro;
  ro.deterministic = true;
  ro.out_dir = out;
  return pipeline::RunVio(source, config, ro);
}

// Distance from each point to the nearest simulated landmark, after moving the points with the
// alignment of the estimated trajectory onto the ground truth.
std::vector<double> DistancesToTruth(const std::vector<io::ColoredPoint>& points, const Trajectory& est) {
  const auto& s = Sequence();
  const auto aligned = eval::AssociateAndAlign(est, io::ToTrajectory(s.gt), eval::EvalOptions());
  std::vector<double> d;
  for (const auto& p : points) {
    const Vec3 q = aligned.alignment.T * p.p_W;
    double best = 1e9;
    for (const auto& l : s.landmarks) best = std::min(best, (l.p_W - q).norm());
    d.push_back(best);
  }
  return d;
}

void CheckOutputs(const std::string& type) {
  const auto dir = test::ScratchDir() / type;
  const pipeline::RunResult r = RunOnSequence(type, dir.string(), true);
  ASSERT_GT(r.trajectory.size(), 100u);

  const auto states = io::ReadStateCsv((dir / "state.csv").string());
  ASSERT_EQ(states.size(), r.trajectory.size());
  int with_sigma = 0;
  for (size_t i = 0; i < states.size(); ++i) {
    EXPECT_EQ(states[i].state.t, r.trajectory[i].t);
    EXPECT_LT((states[i].state.T_W_B.t() - r.trajectory[i].T_W_B.t()).norm(), 1e-12);
    with_sigma += states[i].sigma.allFinite() && (states[i].sigma.array() > 0).all();
  }
  EXPECT_GE(with_sigma, static_cast<int>(states.size()) * 95 / 100) << "rows with all 15 standard deviations";
  const Trajectory as_trajectory = io::ReadTrajectoryAuto((dir / "state.csv").string());
  EXPECT_EQ(as_trajectory.size(), r.trajectory.size());

  const auto points = io::ReadLandmarkPly((dir / "landmarks.ply").string());
  EXPECT_EQ(points.size(), r.landmarks.size());
  EXPECT_GT(points.size(), 50u);
  for (const auto& p : points) EXPECT_TRUE(p.r == 255 && p.g == 255 && p.b == 255) << "no images: white";
  std::vector<double> d = DistancesToTruth(points, r.trajectory);
  const double median = Median(d), p95 = Percentile(d, 0.95);
  std::cout << type << ": " << points.size() << " landmarks, distance to the nearest true landmark median "
            << median * 1000 << " mm, p95 " << p95 * 1000 << " mm\n";
  // The estimators' own points at 1-5 m (stereo baseline 11 cm, 0.5 px): measured (seed 4) sliding
  // window 109 points, median 71 mm, p95 230 mm; MSCKF 89 points, 25 / 101 mm. A wrong frame or
  // stale points would be metres off.
  EXPECT_LT(median, 0.12);
  EXPECT_LT(p95, 0.4);
}

TEST(RunOutputs, SlidingWindowWritesStateCsvAndLandmarksPly) { CheckOutputs("sliding_window"); }

TEST(RunOutputs, MsckfWritesStateCsvAndLandmarksPly) { CheckOutputs("msckf"); }

TEST(RunOutputs, AskingForTheOutputsLeavesTheTrajectoryUnchanged) {
  const auto dir = test::ScratchDir();
  const auto with = RunOnSequence("sliding_window", (dir / "with").string(), true);
  const auto without = RunOnSequence("sliding_window", (dir / "without").string(), false);
  ASSERT_EQ(with.trajectory.size(), without.trajectory.size());
  for (size_t i = 0; i < with.trajectory.size(); ++i) {
    EXPECT_EQ(with.trajectory[i].T_W_B.t(), without.trajectory[i].T_W_B.t()) << i;
    EXPECT_EQ(with.trajectory[i].T_W_B.so3().coeffs(), without.trajectory[i].T_W_B.so3().coeffs()) << i;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "without" / "state.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "without" / "landmarks.ply"));
}

}  // namespace
}  // namespace dkvins::pipeline
