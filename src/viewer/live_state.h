// The viewer's copy of a running pipeline: the RunObserver the runner calls, and the latest-value
// mailbox every browser client reads from.
//
// Pipeline side (OnFrame, OnWindow, OnStats, OnFinished): takes the mutex only to copy small values
// (pose, feature pixels, the image *header*: cv::Mat shares the buffer) and bumps a version; it never
// waits on a client and never encodes anything. Client side (one server thread per client): waits
// for a version change, then TakeDelta copies what is new for that client under the same mutex and
// formats/sends it outside of it. Each client holds one cursor, not a queue: a client that is slow
// sees only the newest frame (the frames it skipped are counted as dropped), and trajectory points
// are sent from where its cursor stands (no point is lost, nothing queues up). Memory per client is
// bounded by the newest values, whatever the client does.
#pragma once
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <vector>

#include "pipeline/run_observer.h"

namespace dkvins::viewer {

// What one client has been sent so far.
struct ClientCursor {
  std::uint64_t frame_version = 0, window_version = 0, stats_version = 0;
  std::size_t trajectory_sent = 0;  // odometry points already sent
  bool finished_sent = false;
  std::uint64_t frames_dropped = 0;  // frames this client never saw (it was busy)
};

// What is new for one client; unset parts did not change.
struct LiveDelta {
  std::optional<pipeline::ObservedFrame> frame;  // newest frame, `left` left empty (see LatestImage)
  std::uint64_t frame_version = 0;
  int image_width = 0, image_height = 0;
  std::size_t trajectory_from = 0;
  Trajectory trajectory;  // odometry points [trajectory_from, trajectory_from + size)
  std::optional<pipeline::ObservedWindow> window;  // keyframes: every keyframe seen so far
  std::optional<pipeline::ObservedStats> stats;
  std::optional<Trajectory> finished_trajectory_loop;  // set once, when the run ended
  bool Empty() const {
    return !frame && trajectory.empty() && !window && !stats && !finished_trajectory_loop;
  }
};

class LiveState : public pipeline::RunObserver {
 public:
  void OnFrame(const pipeline::ObservedFrame& frame) override;
  void OnWindow(const pipeline::ObservedWindow& window) override;
  void OnStats(const pipeline::ObservedStats& stats) override;
  void OnFinished(const Trajectory& trajectory_loop) override;

  // Waits until something is new for `cursor` or `timeout` passed; true when something is new.
  bool WaitForChange(const ClientCursor& cursor, std::chrono::milliseconds timeout) const;
  // Copies what is new for `cursor` (at most max_points trajectory points) and advances it.
  LiveDelta TakeDelta(ClientCursor* cursor, std::size_t max_points = 5000) const;
  // Newest left image (shared buffer) and its frame version; empty before the first image.
  cv::Mat LatestImage(std::uint64_t* version) const;
  std::size_t TrajectorySize() const;
  bool finished() const;
  std::uint64_t frames_dropped_total() const;

 private:
  bool ChangedLocked(const ClientCursor& c) const;

  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  pipeline::ObservedFrame frame_;  // newest
  std::uint64_t frame_version_ = 0, window_version_ = 0, stats_version_ = 0;
  Trajectory trajectory_;
  pipeline::ObservedWindow window_;
  std::map<Timestamp, SE3> keyframes_;  // every keyframe seen in a window, at its newest pose
  pipeline::ObservedStats stats_;
  bool finished_ = false;
  Trajectory trajectory_loop_;
  mutable std::uint64_t frames_dropped_total_ = 0;
};

}  // namespace dkvins::viewer
