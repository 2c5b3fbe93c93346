// Shared setup of the rendered-image VIO tests: a simulated `easy` sequence (seed 2) written to
// DIR/seq, deterministic VIO on it writing DIR/out.
#pragma once
#include <filesystem>

#include "io/trajectory_io.h"
#include "pipeline/frame_source.h"
#include "pipeline/vio_runner.h"
#include "sim/euroc_writer.h"
#include "sim/sim_options.h"

namespace dkvins::test {

inline pipeline::RunResult RunOnRenderedEasy(const std::filesystem::path& dir, double duration_s,
                                             const pipeline::SystemConfig& config) {
  sim::SimOptions so;
  so.trajectory = sim::TrajectoryKind::kEasy;
  so.duration_s = duration_s;
  so.seed = 2;
  so.progress = false;
  sim::WriteEurocSequence(so, (dir / "seq").string());
  auto source = pipeline::OpenFrameSource((dir / "seq").string());
  pipeline::RunOptions ro;
  ro.deterministic = true;
  ro.out_dir = (dir / "out").string();
  return pipeline::RunVio(*source, config, ro);
}

inline Trajectory RenderedGroundTruth(const std::filesystem::path& dir) {
  return io::ReadTrajectoryAuto((dir / "seq/mav0/state_groundtruth_estimate0/data.csv").string());
}

}  // namespace dkvins::test
