// The Gaussian-splat map trained on a background thread while tracking runs (issue 21,
// `map.enabled: true`). The tracking side only calls AddKeyframe (a time and a body pose): it
// copies them into a bounded queue and returns; when the queue is full the keyframe is dropped
// and counted, never waited for. The mapper thread loads the keyframe's stereo pair through
// `load` (on its own thread), rectifies it, seeds where the map does not explain it yet, and
// trains whenever no keyframe waits: half the steps on the newest `recent_keyframes`, half on
// any mapped keyframe. Finish() stops taking keyframes, seeds those still queued, moves the
// splats with their keyframes to the loop-corrected poses (loop_deformation.h) and refines.
// The thread runs under SCHED_IDLE (or at `nice`) so that it takes only the CPU tracking leaves. Its map depends on timing
// (how many steps fit between keyframes): it is not part of --deterministic's guarantee, which
// is about the trajectory (the mapper never feeds back into tracking).
#pragma once
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "core/lie.h"
#include "core/time.h"
#include "core/trajectory.h"
#include "map/live_map_options.h"
#include "map/map_builder.h"
#include "map/stereo_rectify.h"

namespace dkvins::map {

// Loads the raw stereo pair of the frame at t (the mapper thread calls it); false: not found.
using StereoLoader = std::function<bool(Timestamp t, cv::Mat* left, cv::Mat* right)>;

struct LiveMapStats {
  int offered = 0, queued = 0, dropped = 0, mapped = 0, not_loaded = 0;
  long iterations = 0, final_iterations = 0;
  size_t seeded = 0, moved_by_loop = 0;
  double seconds = 0;  // mapper thread wall time
  // options.loop_evaluation: revisited held-out frames (not mapped) before the loop correction (at
  // the poses the mapper had), right after moving, after the final iterations, and the control
  // (the final iterations without the correction); frames = 0 when not run.
  ImageMetrics loop_before, loop_deformed, loop_refined, loop_control;
  bool idle_scheduled = false;  // the mapper thread runs under SCHED_IDLE
};

// Lowers the calling thread's priority as `o` says: SCHED_IDLE when o.idle_priority (true when
// that took effect; on failure, or without it, niceness o.nice).
bool LowerThisThreadPriority(const LiveMapOptions& o);

class LiveMapper {
 public:
  LiveMapper(const LiveMapOptions& options, StereoRectifier rectifier, StereoLoader load);
  ~LiveMapper();  // stops the thread (without the final refinement)
  LiveMapper(const LiveMapper&) = delete;
  LiveMapper& operator=(const LiveMapper&) = delete;

  // Tracking thread: never blocks on the mapper beyond a short lock.
  void AddKeyframe(Timestamp t, const SE3& T_W_B);
  // After the run: trajectory_loop (empty: no loop correction) gives every mapped keyframe's
  // corrected body pose; returns the finished set.
  const GaussianSet& Finish(const Trajectory& trajectory_loop);
  LiveMapStats stats() const;

 private:
  struct Pending {
    Timestamp t;
    SE3 T_W_B;
  };
  void Run();
  bool MapKeyframe(const Pending& p);
  void TrainFinal(Trainer* trainer, std::mt19937_64 rng);  // final_iterations steps
  // Moves the map to trajectory_loop's poses (seeding rule), trains the final steps, and with
  // options.loop_evaluation scores the revisited frames around it (stats_.loop_*).
  void CorrectForLoopAndTrain(const Trajectory& trajectory_loop);
  // Held-out frames of trajectory_loop for options.loop_evaluation: T_W_C at the corrected poses.
  std::vector<MapFrame> LoopEvaluationFrames(const Trajectory& trajectory_loop);
  int PickView();

  LiveMapOptions o_;
  MapBuildOptions build_;
  StereoRectifier rect_;
  StereoLoader load_;
  GaussianSet set_;
  std::vector<MapFrame> frames_;  // mapped keyframes (images kept for training), time order
  std::vector<TrainingView> views_;
  std::unique_ptr<Trainer> trainer_;
  std::mt19937_64 rng_{1};

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Pending> queue_;
  bool stop_ = false;
  LiveMapStats stats_;
  std::thread thread_;
};

}  // namespace dkvins::map
