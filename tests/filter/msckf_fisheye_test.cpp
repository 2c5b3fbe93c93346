// The MSCKF on a fisheye rig (issue 19) with ground-truth feature tracks: the feature-level
// simulation through TUM-VI's 512x512 equidistant lenses (sim/sim_cameras.h), rays out to ~85 deg,
// 1 px noise on the raw pixel. With one noise for every normalized-plane row the outer
// observations count as if 16x (60 deg) to 100x (80 deg) more precise than they are; whitened by
// the lens (Msckf::WhitenByLens, backend/observation_whitening.h) each counts by its pixel noise.
// The sliding window's counterpart: tests/backend/fisheye_whitening_test.cpp.
#include <iostream>

#include <gtest/gtest.h>

#include "filter/msckf.h"
#include "sim/feature_sim.h"
#include "support/feature_sequence_run.h"

namespace dkvins::filter {
namespace {

using dkvins::test::FisheyeRun;

FisheyeRun RunKb4(bool whiten_by_lens) {
  const sim::FeatureSequence& s = dkvins::test::FisheyeFeatureSequence();
  backend::EstimatorOptions eo;  // configs/sim/stereo_imu_fisheye.yaml's scales
  eo.type = backend::kMsckfType;
  eo.focal_px = 190.0;
  eo.whiten_by_lens = whiten_by_lens;
  Msckf e(eo, MsckfOptions{}, s.cameras, s.noise);
  return dkvins::test::RunOnFisheyeSequence(&e);
}

// Measured (Release, 8 s, 1000 landmarks): whitened by the lens 0.0134 m, one noise for every row
// (the filter before WhitenByLens) 0.0167 m.
TEST(MsckfFisheye, WideAngleGroundTruthTracksWhitenedByTheLensStayAccurate) {
  const FisheyeRun lens = RunKb4(true), single = RunKb4(false);
  std::cout << "msckf, kb4 ground-truth tracks, 8 s easy seed 1: ATE whitened by the lens " << lens.ate_m
            << " m (resets " << lens.resets << "), one noise for every row " << single.ate_m << " m (resets "
            << single.resets << ")\n";
  EXPECT_EQ(lens.resets, 0);
  EXPECT_LT(lens.ate_m, 0.02);
  EXPECT_LT(lens.ate_m, 0.9 * single.ate_m);
}

}  // namespace
}  // namespace dkvins::filter
