#include "pipeline/frame_stages.h"

#include <chrono>
#include <set>
#include <utility>

#include "core/elapsed.h"
#include "core/error.h"
#include "core/log.h"

namespace dkvins::pipeline {

FrameProducer::FrameProducer(FrameSource& source, const SystemConfig& config, RunControl& control, RealtimePacer* pacer,
                             const StopToken* stop, bool keep_images, bool reuse_features)
    : source_(source),
      config_(config),
      control_(control),
      pacer_(pacer),
      stop_(stop),
      keep_images_(keep_images),
      reuse_features_(reuse_features) {
  if (config.frontend.gyro_prediction && backend::UsesImu(config.estimator.mode)) gyro_.emplace(source.cameras()[0].T_B_C);
}

bool FrameProducer::Next(TrackedInput* out) {
  FrameInput in;
  *out = TrackedInput();  // deterministic runs reuse one TrackedInput: no field of the last frame stays
  if (control_.StopBeforeRead(frames_read_) || !source_.Next(&in)) return false;
  ++frames_read_;
  if (control_.StopAt(in.t)) return false;
  const bool admitted = !pacer_ || pacer_->Admit(in.t, stop_);  // waits until the frame is due
  const auto t0 = std::chrono::steady_clock::now();
  if (gyro_) gyro_->AddImu(in.imu);
  out->features.t = in.t;  // also for skipped and dropped frames (timing, last_frame_t)
  out->imu = std::move(in.imu);
  out->valid = !in.skip;
  if (!admitted) {
    out->valid = false;  // behind: dropped, its IMU goes on to the next frame
    ++realtime_dropped_;
    return true;
  }
  if (in.skip) {
    ++skipped_;
    return true;
  }
  if (in.has_images) Track(in, out);
  else out->features = std::move(in.features);
  out->features.t = in.t;  // a feature source's frame replaced it
  if (out->valid) velocity_.Fill(&out->features);  // image-plane velocities (online time offset)
  out->tracked = out->valid;
  out->tracking_ms = out->tracked ? MsSince(t0) : 0.0;
  return true;
}

void FrameProducer::Track(FrameInput& in, TrackedInput* out) {
  const auto& cams = source_.cameras();
  const bool stereo = backend::UsesStereo(config_.estimator.mode);
  if (keep_images_) out->left = in.left;
  if (!tracker_) tracker_ = frontend::MakeTracker(config_.frontend, cams[0], cams.size() > 1 && stereo ? &cams[1] : nullptr);
  try {
    if (gyro_)
      if (const auto R = gyro_->Predict(in.t)) tracker_->SetPredictedRotation(*R);
    out->features = tracker_->Track(in.t, in.left, stereo ? in.right : cv::Mat());
    if (reuse_features_) out->left_features = tracker_->LastLeftFeatures();
    if (gyro_) gyro_->FrameTracked(in.t);
  } catch (const DataError& e) {
    spdlog::warn("frame {}: {}; frame skipped", in.t, e.what());
    out->valid = false;
    ++skipped_;
  }
}

FrameConsumer::FrameConsumer(backend::VioEstimator& estimator, loop::LoopCloser* closer, int window_size,
                             RunObserver* observer, io::TumStreamWriter* stream, const RealtimePacer* pacer,
                             ProgressReporter* progress, RunResult* result)
    : estimator_(estimator),
      closer_(closer),
      window_size_(window_size),
      observer_(observer),
      stream_(stream),
      pacer_(pacer),
      progress_(progress),
      result_(result),
      feed_(observer) {}

void FrameConsumer::Consume(TrackedInput& in) {
  const auto t0 = std::chrono::steady_clock::now();
  pending_imu_.insert(pending_imu_.end(), in.imu.begin(), in.imu.end());
  if (in.valid) {
    estimator_.ProcessFrame(in.features, pending_imu_);
    pending_imu_.clear();
    if (auto p = estimator_.LatestPose()) {
      result_->trajectory.push_back(*p);
      if (states_) RecordState(*p);
      if (stream_) {
        const auto s0 = std::chrono::steady_clock::now();
        stream_->Add(*p);
        stream_ms_.push_back(MsSince(s0));
      }
      if (pacer_) latency_ms_.push_back(MsSince(pacer_->Due(in.features.t)));
    }
    for (const auto& k : estimator_.TakeFinishedKeyframes()) result_->keyframes.push_back(k);
    if (!closer_ && !landmarks_ && observer_) estimator_.TakeFinishedKeyframeData();  // only the window's are shown
    if (closer_ || landmarks_) HandOnKeyframes(in);
  }
  // Recorded in the consumer, both times of the same frame together (skipped frames included).
  result_->frame_timing.push_back({in.features.t, in.tracked, in.tracking_ms, MsSince(t0), in.features.timing});
  if (in.valid)
    feed_.Frame(in.features, in.left, estimator_, closer_, in.tracking_ms, result_->frame_timing.back().estimator_ms);
  ++done_;
  last_frame_t_ = in.features.t;
  if (progress_) progress_->Update(done_);
}

void FrameConsumer::HandOnKeyframes(const TrackedInput& in) {
  if (!in.left.empty()) keyframe_images_[in.features.t] = KeyframeImage{in.left, in.left_features};
  for (const auto& kd : estimator_.TakeFinishedKeyframeData()) {
    if (landmarks_) landmarks_->Add(kd, ImageOf(kd));
    if (closer_) AddKeyframe(kd, in.features.t);
  }
  // Only frames still in the window can become keyframes later: keep exactly those (a count cap
  // dropped the images of window keyframes while a static start filled the map with frames that
  // never became keyframes). Before initialization the window is not known: keep the newest
  // window_size + 2.
  const auto window = estimator_.WindowKeyframes();
  if (!window.empty()) {
    std::set<Timestamp> in_window;
    for (const auto& k : window) in_window.insert(k.t);
    for (auto it = keyframe_images_.begin(); it != keyframe_images_.end();)
      it = in_window.count(estimator_.ImuClockStamp(it->first)) ? std::next(it) : keyframe_images_.erase(it);
  } else {
    while (static_cast<int>(keyframe_images_.size()) > window_size_ + 2) keyframe_images_.erase(keyframe_images_.begin());
  }
}

// A keyframe that left the window (or is flushed at the end), with its image and front-end
// features when they were kept.
void FrameConsumer::AddKeyframe(const KeyframeData& kd, Timestamp now) {
  const auto it = keyframe_images_.find(kd.CameraStamp());
  if (it == keyframe_images_.end()) closer_->AddKeyframe(kd, cv::Mat(), now);
  else closer_->AddKeyframe(kd, it->second.image, now, it->second.features);
}

cv::Mat FrameConsumer::ImageOf(const KeyframeData& kd) const {
  const auto it = keyframe_images_.find(kd.CameraStamp());
  return it == keyframe_images_.end() ? cv::Mat() : it->second.image;
}

// The state of the frame whose pose was just output, with its standard deviations when the
// estimator has them (NaN otherwise).
void FrameConsumer::RecordState(const StampedPose& pose) {
  const auto x = estimator_.LatestState();
  if (!x) return;
  io::StateCsvRow row;
  row.state.t = pose.t;
  row.state.T_W_B = x->T_W_B;
  row.state.v_W = x->v_W;
  row.state.gyro_bias = x->bg;
  row.state.accel_bias = x->ba;
  if (const auto P = estimator_.LatestStateCovariance()) row.sigma = backend::StdDevOf(*P);
  result_->states.push_back(row);
}

void FrameConsumer::Finish(bool interrupted) {
  for (const auto& k : estimator_.WindowKeyframes()) result_->keyframes.push_back(k);
  if (landmarks_)
    for (const auto& kd : estimator_.WindowKeyframeData()) landmarks_->Add(kd, ImageOf(kd));
  if (closer_) {
    const auto f0 = std::chrono::steady_clock::now();
    if (interrupted) {
      // Bounded stop: finish the keyframe in hand, drop the backlog and the window's keyframes.
      loop_abandoned_ = closer_->AbandonQueued() + static_cast<int>(estimator_.WindowKeyframeData().size());
    } else {
      const Timestamp last = result_->trajectory.empty() ? 0 : result_->trajectory.back().t;
      for (const auto& kd : estimator_.WindowKeyframeData()) AddKeyframe(kd, last);
      closer_->Finish();
    }
    loop_finish_s_ = SecondsSince(f0);
    result_->trajectory_loop = closer_->CorrectTrajectory(result_->trajectory);
  }
  feed_.Finished(result_->trajectory_loop);
}

}  // namespace dkvins::pipeline
