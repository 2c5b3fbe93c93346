// The runner's side of RunObserver (run_observer.h): turns the estimator's and loop closer's state
// into observed values, at frame rate for the frame and at most every `slow_period_s` of wall time
// for the window (landmarks, keyframes, loops) and the stats. Never waits on the loop closer: while
// its thread holds the pose graph the loops are read on a later tick.
#pragma once
#include <chrono>

#include "backend/vio_estimator.h"
#include "loop/loop_closer.h"
#include "pipeline/run_observer.h"

namespace dkvins::pipeline {

class ObserverFeed {
 public:
  explicit ObserverFeed(RunObserver* observer, double slow_period_s = 0.5)
      : observer_(observer), slow_period_s_(slow_period_s) {}

  // After the estimator processed `features` (left: its raw left image, may be empty).
  void Frame(const FeatureFrame& features, const cv::Mat& left, const backend::VioEstimator& estimator,
             const loop::LoopCloser* closer, double tracking_ms, double estimator_ms);
  void Finished(const Trajectory& trajectory_loop);

 private:
  void Slow(const backend::VioEstimator& estimator, const loop::LoopCloser* closer, double tracking_ms,
            double estimator_ms);

  RunObserver* observer_;
  double slow_period_s_;
  int frames_ = 0, frames_at_last_slow_ = 0;
  std::chrono::steady_clock::time_point last_slow_{};
  ObservedWindow window_;  // loops and corrected keyframes persist between successful reads
};

}  // namespace dkvins::pipeline
