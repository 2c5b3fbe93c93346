// The two stages of a run, one frame at a time (pipeline/vio_runner.cpp drives them, in one
// thread or in two joined by a bounded queue):
//   FrameProducer: reads the source, paces (--realtime), tracks, fills image-plane velocities.
//   FrameConsumer: the estimator, loop closure's keyframes, the streamed trajectory, the observer.
// One plain type, TrackedInput, passes between them.
#pragma once
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "backend/vio_estimator.h"
#include "core/feature_frame.h"
#include "core/measurements.h"
#include "frontend/feature_velocity.h"
#include "frontend/tracker.h"
#include "io/tum_stream_writer.h"
#include "loop/loop_closer.h"
#include "pipeline/frame_source.h"
#include "pipeline/gyro_prediction.h"
#include "pipeline/landmark_map.h"
#include "pipeline/observer_feed.h"
#include "pipeline/progress.h"
#include "pipeline/realtime_pacer.h"
#include "pipeline/run_control.h"
#include "pipeline/system_config.h"
#include "pipeline/vio_runner.h"

namespace dkvins::pipeline {

struct TrackedInput {
  FeatureFrame features;
  ImuSamples imu;
  cv::Mat left;  // kept for loop closure (keyframe descriptors) and the run observer
  std::shared_ptr<const frontend::ExtractedFeatures> left_features;  // the tracker's, for loop closure
  bool valid = true;
  bool tracked = false;    // the front-end ran on this frame (not skipped, not dropped)
  double tracking_ms = 0;  // its time (0 when not tracked)
};

class FrameProducer {
 public:
  // keep_images: pass the left image on (loop closure, observer); reuse_features: and the
  // tracker's left features (loop closure describes keyframes with them).
  FrameProducer(FrameSource& source, const SystemConfig& config, RunControl& control, RealtimePacer* pacer,
                const StopToken* stop, bool keep_images, bool reuse_features);
  // The next frame read (skipped and dropped frames included, marked invalid); false at the end
  // of the data or at a stop.
  bool Next(TrackedInput* out);
  int skipped() const { return skipped_; }
  int realtime_dropped() const { return realtime_dropped_; }

 private:
  void Track(FrameInput& in, TrackedInput* out);

  FrameSource& source_;
  const SystemConfig& config_;
  RunControl& control_;
  RealtimePacer* pacer_;
  const StopToken* stop_;
  bool keep_images_, reuse_features_;
  std::unique_ptr<frontend::Tracker> tracker_;      // made with the first image
  std::optional<GyroRotationPredictor> gyro_;  // gyro hint: camera rotation since the last tracked frame
  frontend::FeatureVelocity velocity_;              // image-plane velocities, whatever the source
  int frames_read_ = 0, skipped_ = 0, realtime_dropped_ = 0;
};

class FrameConsumer {
 public:
  // closer, stream, pacer, progress may be null. Appends to result's trajectory, keyframes and
  // frame_timing.
  FrameConsumer(backend::VioEstimator& estimator, loop::LoopCloser* closer, int window_size, RunObserver* observer,
                io::TumStreamWriter* stream, const RealtimePacer* pacer, ProgressReporter* progress, RunResult* result);
  // Optional outputs: every frame's state (result's states: OUT/state.csv) and the keyframes'
  // landmarks (OUT/landmarks.ply; the estimator's keyframe data must be on, images kept).
  void CollectOutputs(bool states, LandmarkMap* landmarks) {
    states_ = states;
    landmarks_ = landmarks;
  }
  void Consume(TrackedInput& in);
  // At the end: the window's keyframes to the keyframe list and (not interrupted) to loop
  // closure, which finishes; interrupted, loop closure's backlog is dropped. Fills the
  // loop-corrected trajectory and tells the observer.
  void Finish(bool interrupted);

  int frames_done() const { return done_; }
  std::optional<Timestamp> last_frame_t() const { return last_frame_t_; }
  const std::vector<double>& stream_ms() const { return stream_ms_; }    // each streamed write
  const std::vector<double>& latency_ms() const { return latency_ms_; }  // --realtime: due -> pose out
  int loop_abandoned() const { return loop_abandoned_; }
  double loop_finish_s() const { return loop_finish_s_; }

 private:
  // What loop closure needs of a frame that may still become a keyframe.
  struct KeyframeImage {
    cv::Mat image;
    std::shared_ptr<const frontend::ExtractedFeatures> features;
  };
  void HandOnKeyframes(const TrackedInput& in);
  void AddKeyframe(const KeyframeData& kd, Timestamp now);
  cv::Mat ImageOf(const KeyframeData& kd) const;  // empty when not kept
  void RecordState(const StampedPose& pose);

  backend::VioEstimator& estimator_;
  loop::LoopCloser* closer_;
  int window_size_;
  RunObserver* observer_;
  io::TumStreamWriter* stream_;
  const RealtimePacer* pacer_;
  ProgressReporter* progress_;
  RunResult* result_;
  ObserverFeed feed_;
  bool states_ = false;
  LandmarkMap* landmarks_ = nullptr;
  ImuSamples pending_imu_;  // IMU of skipped frames is carried to the next valid one
  std::map<Timestamp, KeyframeImage> keyframe_images_;  // frames that may still become keyframes
  std::vector<double> stream_ms_, latency_ms_;
  int done_ = 0;
  std::optional<Timestamp> last_frame_t_;
  int loop_abandoned_ = 0;
  double loop_finish_s_ = 0;
};

}  // namespace dkvins::pipeline
