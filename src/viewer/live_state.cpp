#include "viewer/live_state.h"

#include <algorithm>

namespace dkvins::viewer {

void LiveState::OnFrame(const pipeline::ObservedFrame& frame) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    frame_ = frame;  // the image header only: the pixels stay where the pipeline put them
    ++frame_version_;
    if (frame.T_W_B) trajectory_.push_back({frame.t, *frame.T_W_B});
  }
  changed_.notify_all();
}

void LiveState::OnWindow(const pipeline::ObservedWindow& window) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    window_.landmarks = window.landmarks;
    window_.corrected_keyframes = window.corrected_keyframes;
    window_.loops = window.loops;
    for (const auto& k : window.keyframes) keyframes_[k.t] = k.T_W_B;
    ++window_version_;
  }
  changed_.notify_all();
}

void LiveState::OnStats(const pipeline::ObservedStats& stats) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_ = stats;
    ++stats_version_;
  }
  changed_.notify_all();
}

void LiveState::OnFinished(const Trajectory& trajectory_loop) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    trajectory_loop_ = trajectory_loop;
    finished_ = true;
  }
  changed_.notify_all();
}

bool LiveState::ChangedLocked(const ClientCursor& c) const {
  return c.frame_version != frame_version_ || c.window_version != window_version_ ||
         c.stats_version != stats_version_ || c.trajectory_sent < trajectory_.size() || (finished_ && !c.finished_sent);
}

bool LiveState::WaitForChange(const ClientCursor& cursor, std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return ChangedLocked(cursor); });
}

LiveDelta LiveState::TakeDelta(ClientCursor* c, std::size_t max_points) const {
  std::lock_guard<std::mutex> lock(mutex_);
  LiveDelta d;
  if (c->frame_version != frame_version_) {
    // Latest value: the frames between the last one sent and this one are dropped for this client.
    if (c->frame_version != 0 && frame_version_ > c->frame_version + 1) {
      const std::uint64_t dropped = frame_version_ - c->frame_version - 1;
      c->frames_dropped += dropped;
      frames_dropped_total_ += dropped;
    }
    d.frame = frame_;
    d.frame->left = cv::Mat();
    d.image_width = frame_.left.cols;
    d.image_height = frame_.left.rows;
    d.frame_version = c->frame_version = frame_version_;
  }
  if (c->trajectory_sent < trajectory_.size()) {
    const std::size_t n = std::min(max_points, trajectory_.size() - c->trajectory_sent);
    d.trajectory_from = c->trajectory_sent;
    d.trajectory.assign(trajectory_.begin() + c->trajectory_sent, trajectory_.begin() + c->trajectory_sent + n);
    c->trajectory_sent += n;
  }
  if (c->window_version != window_version_) {
    d.window = window_;
    for (const auto& [t, T] : keyframes_) d.window->keyframes.push_back({t, T});
    c->window_version = window_version_;
  }
  if (c->stats_version != stats_version_) {
    d.stats = stats_;
    c->stats_version = stats_version_;
  }
  // The end is announced after the last trajectory point went out.
  if (finished_ && !c->finished_sent && c->trajectory_sent == trajectory_.size()) {
    d.finished_trajectory_loop = trajectory_loop_;
    c->finished_sent = true;
  }
  return d;
}

cv::Mat LiveState::LatestImage(std::uint64_t* version) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (version) *version = frame_version_;
  return frame_.left;
}

std::size_t LiveState::TrajectorySize() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return trajectory_.size();
}

bool LiveState::finished() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return finished_;
}

std::uint64_t LiveState::frames_dropped_total() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return frames_dropped_total_;
}

}  // namespace dkvins::viewer
