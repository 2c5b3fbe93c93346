// Front-end benchmark: runs trackers (any name MakeTracker accepts) over the stereo frames of an
// EuRoC-format folder, clean and under synthetic degradations (sim/image_degradation.h, applied on
// the fly to both images of a pair with the same parameters), and measures per front-end and
// degradation:
//  * features / temporal matches (track_length > 1) / stereo matches per frame;
//  * stereo inlier ratio: fraction of stereo matches with epipolar distance < threshold under the
//    calibrated T_C1_C0 (raw distances reported too, since trackers gate on the same test);
//  * temporal inlier ratio, when ground truth exists: a match of frame k-1 -> k is an inlier when
//    its epipolar distance under the ground-truth relative pose T_Ck_Ckm1 (ground truth
//    interpolated at the image stamps, body -> cam0 from the calibration) is < threshold. Pure
//    rotation between frames makes this test weak (the epipolar geometry degenerates);
//  * track lengths: the final length of every track (id) seen, in frames: median, p90, histogram;
//  * repeatability (survival): over consecutive frame pairs (k-1, k), the number of frame-(k-1)
//    features whose id is still tracked in frame k, divided by the number of frame-(k-1)
//    features (pooled over all pairs);
//  * milliseconds per Tracker::Track call (image loading and degradation excluded): median, p90;
//  * optionally VIO ATE (RunVio with the config's tracker overridden, SE3 alignment) when the
//    dataset has ground truth.
// A front-end that cannot be built or fails while tracking gives a cell with `error` set; the
// run goes on with the others.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "core/lie.h"
#include "pipeline/frame_source.h"
#include "pipeline/system_config.h"
#include "sim/image_degradation.h"

namespace dkvins::bench {

struct FrontendBenchOptions {
  std::string dataset_dir;
  std::vector<std::string> frontends = {"klt"};
  std::vector<sim::DegradationSpec> degradations;  // "clean" is always run first (added if absent)
  pipeline::SystemConfig config;                           // frontend.tracker is overridden per front-end
  int max_frames = -1;                             // -1: all stereo frames
  double inlier_threshold_px = 1.0;
  bool run_vio = false;
  std::string vio_out_dir;  // if set, VIO outputs go to vio_out_dir/<frontend>__<degradation index>
  // Applied as T_Ck_Ckm1 <- perturbation * T_Ck_Ckm1 before the temporal test (tests use it to
  // check that the ground-truth test detects a wrong pose); identity normally.
  SE3 gt_relative_perturbation;
  std::string Check() const;  // "" when valid
};

// Upper bounds (inclusive) of the track-length histogram bins; the last bin is open.
const std::vector<int>& TrackLengthBinEdges();  // 1, 2, 3, 5, 10, 20, 50, then > 50

struct FrontendBenchCell {
  std::string frontend, degradation;
  std::string error;  // non-empty: the cell failed, statistics below are not valid
  int frames = 0;
  double features_per_frame = 0, temporal_matches_per_frame = 0, stereo_matches_per_frame = 0;
  double stereo_inlier_ratio = 0, stereo_epipolar_median_px = 0, stereo_epipolar_p90_px = 0;
  bool has_ground_truth = false;
  double temporal_inlier_ratio = 0, temporal_epipolar_median_px = 0, temporal_epipolar_p90_px = 0;
  int temporal_checked = 0;  // matches tested against ground truth
  double repeatability = 0;
  double track_length_median = 0, track_length_p90 = 0;
  std::vector<int> track_length_histogram;  // counts per TrackLengthBinEdges() bin (+ open bin)
  int num_tracks = 0;
  double ms_median = 0, ms_p90 = 0, ms_mean = 0;
  // VIO (run_vio and ground truth present).
  bool vio_run = false;
  std::string vio_error;
  double vio_ate_rmse_m = 0;
  int vio_poses = 0;
};

struct FrontendBenchReport {
  std::string dataset;
  int num_frames = 0;   // stereo frames used
  bool stereo = false;
  bool has_ground_truth = false;
  double inlier_threshold_px = 1.0;
  std::vector<std::string> frontends;
  std::vector<std::string> degradations;  // labels, "clean" first
  std::vector<FrontendBenchCell> cells;   // frontend-major
  const FrontendBenchCell* Find(const std::string& frontend, const std::string& degradation) const;
};

// Throws ConfigError on bad options, DataError when the dataset cannot be opened; per front-end
// failures go into the cells.
FrontendBenchReport RunFrontendBench(const FrontendBenchOptions& options);

nlohmann::json ToJson(const FrontendBenchReport& report);
std::string ToMarkdown(const FrontendBenchReport& report);
// Bar charts (PNG, drawn with OpenCV like eval/plot): one per metric, grouped by degradation with
// one bar per front-end. Returns the file names written into dir.
std::vector<std::string> WriteFrontendBenchPlots(const std::string& dir, const FrontendBenchReport& report);
// report.md, report.json and the plots into out_dir (created). Throws DataError on write errors.
void WriteFrontendBenchReport(const std::string& out_dir, const FrontendBenchReport& report);

// An EuRoC frame source whose images are degraded on the fly (frame index = position in the
// sequence, camera 0 / 1), for VIO under degradation.
class DegradedFrameSource : public pipeline::FrameSource {
 public:
  DegradedFrameSource(const std::string& dir, sim::DegradationSpec spec);
  bool Next(pipeline::FrameInput* out) override;
  int size() const override { return inner_.size(); }
  const std::vector<CameraCalibration>& cameras() const override { return inner_.cameras(); }
  const ImuNoise& imu_noise() const override { return inner_.imu_noise(); }
  bool has_imu() const override { return inner_.has_imu(); }

 private:
  pipeline::EurocFrameSource inner_;
  sim::DegradationSpec spec_;
  std::uint64_t index_ = 0;
};

}  // namespace dkvins::bench
