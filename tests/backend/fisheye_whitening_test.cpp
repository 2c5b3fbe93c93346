// The sliding window on a fisheye rig (issue 19) with ground-truth feature tracks: the
// feature-level simulation through TUM-VI's 512x512 equidistant lenses (sim/sim_cameras.h), every
// landmark in front of the camera and inside the image (rays out to ~85 deg, where one normalized
// unit is a tenth of the centre's pixels), 1 px noise on the raw pixel. Weighed by a single
// focal / sigma the outer observations count as if 16x (60 deg) to 100x (80 deg) more precise than
// they are; whitened by the lens (observation_whitening.h) every one counts by its pixel noise.
#include <iostream>

#include <gtest/gtest.h>

#include "backend/estimator.h"
#include "sim/feature_sim.h"
#include "support/feature_sequence_run.h"

namespace dkvins::backend {
namespace {

using dkvins::test::FisheyeRun;

FisheyeRun RunKb4(bool whiten_by_lens) {
  const sim::FeatureSequence& s = dkvins::test::FisheyeFeatureSequence();
  EstimatorOptions eo = test::IterationBoundedOptions();  // configs/sim/stereo_imu_fisheye.yaml's scales
  eo.focal_px = 190.0;
  eo.whiten_by_lens = whiten_by_lens;
  Estimator e(eo, s.cameras, s.noise);
  return dkvins::test::RunOnFisheyeSequence(&e);
}

// Measured (Release, 8 s, 1000 landmarks): whitened by the lens 0.0147 m, by one focal length (the
// estimator before observation_whitening.h) 0.0415 m.
TEST(FisheyeWhitening, WideAngleGroundTruthTracksWhitenedByTheLensStayAccurate) {
  const FisheyeRun lens = RunKb4(true), single = RunKb4(false);
  std::cout << "kb4 ground-truth tracks, 8 s easy seed 1: ATE whitened by the lens " << lens.ate_m
            << " m (resets " << lens.resets << "), by one focal length " << single.ate_m << " m (resets "
            << single.resets << ")\n";
  EXPECT_EQ(lens.resets, 0);
  EXPECT_LT(lens.ate_m, 0.02);
  EXPECT_LT(lens.ate_m, 0.5 * single.ate_m);
}

}  // namespace
}  // namespace dkvins::backend
