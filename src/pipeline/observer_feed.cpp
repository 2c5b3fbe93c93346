#include "pipeline/observer_feed.h"

#include "backend/estimator.h"  // EstimatorStats
#include "core/elapsed.h"

namespace dkvins::pipeline {
namespace {
double Last(const std::vector<double>& v) { return v.empty() ? 0.0 : v.back(); }
}  // namespace

void ObserverFeed::Frame(const FeatureFrame& features, const cv::Mat& left, const backend::VioEstimator& estimator,
                         const loop::LoopCloser* closer, double tracking_ms, double estimator_ms) {
  if (!observer_) return;
  ++frames_;
  ObservedFrame f;
  f.t = features.t;
  f.index = frames_;
  if (auto p = estimator.LatestPose()) f.T_W_B = p->T_W_B;
  f.left = left;
  f.features.reserve(features.features.size());
  for (const auto& tf : features.features)
    f.features.push_back({tf.id, static_cast<float>(tf.uv0.x()), static_cast<float>(tf.uv0.y()), tf.track_length,
                          tf.has_right});
  observer_->OnFrame(f);
  const auto now = std::chrono::steady_clock::now();
  if (frames_ == 1 || SecondsSince(last_slow_) >= slow_period_s_) {
    Slow(estimator, closer, tracking_ms, estimator_ms);
    last_slow_ = now;
  }
}

void ObserverFeed::Slow(const backend::VioEstimator& estimator, const loop::LoopCloser* closer, double tracking_ms,
                        double estimator_ms) {
  window_.landmarks.clear();
  for (const auto& kd : estimator.WindowKeyframeData())
    for (const auto& kf : kd.features)
      if (kf.has_point) window_.landmarks.push_back(kf.p_W);
  window_.keyframes = estimator.WindowKeyframes();
  if (closer) {
    std::vector<loop::LoopMatch> loops;
    if (closer->TryPeek(&loops, &window_.corrected_keyframes)) {
      window_.loops.clear();
      for (const auto& l : loops) window_.loops.push_back({l.t_query, l.t_candidate, l.inliers});
    }
  }
  observer_->OnWindow(window_);

  const auto& st = estimator.stats();
  ObservedStats s;
  s.frames = frames_;
  s.keyframes = st.keyframes;
  s.resets = st.resets;
  s.loops = static_cast<int>(window_.loops.size());
  const double dt = SecondsSince(last_slow_);
  s.fps = frames_at_last_slow_ > 0 && dt > 0 ? (frames_ - frames_at_last_slow_) / dt : 0.0;
  frames_at_last_slow_ = frames_;
  s.stage_ms = {{"tracking", tracking_ms},
                {"estimator", estimator_ms},
                {"preintegration", Last(st.preintegration_ms)},
                {"optimization", Last(st.optimization_ms)},
                {"marginalization", Last(st.marginalization_ms)}};
  observer_->OnStats(s);
}

void ObserverFeed::Finished(const Trajectory& trajectory_loop) {
  if (observer_) observer_->OnFinished(trajectory_loop);
}

}  // namespace dkvins::pipeline
