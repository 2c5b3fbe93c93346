// Loop closure for a VIO run: keyframe database, detector and pose graph.
//
// Keyframes that leave the estimator's window are added with their left image; each is
// described (binary descriptors), queried against the database, verified, and on a loop the
// pose graph is optimized, which corrects all later poses (the correction of a pose is that of
// the latest keyframe before it). Runs in its own thread, or synchronously (deterministic).
//
// Segments: each estimator reset starts a new odometry segment whose offset (x, y, z, yaw) to
// the map is unknown. The first segment defines the map frame unless a map was loaded; any
// other segment is relocalized by its first verified loop to a linked segment, after which its
// outputs are in the map frame. A loaded map is one fixed segment (-1).
#pragma once
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "core/keyframe.h"
#include "camera/camera.h"
#include "core/bounded_queue.h"
#include "core/trajectory.h"
#include "frontend/frontend_options.h"
#include "loop/bow_database.h"
#include "loop/keyframe_describer.h"
#include "loop/loop_detector.h"
#include "loop/loop_keyframe.h"
#include "loop/loop_options.h"
#include "loop/pose_graph.h"

namespace dkvins::loop {

struct LoopStats {
  int keyframes = 0, queries = 0, candidates = 0, verified = 0, rejected = 0;
  int loops_applied = 0, relocalizations = 0, map_keyframes = 0;
  int described_from_frontend = 0;  // keyframes described with the front-end's extraction
  int undescribed = 0;              // keyframes left out of place recognition (describe_interval_s)
  std::vector<LoopMatch> loops;  // accepted, in order
  std::map<std::string, int> rejection_reasons;
  std::vector<double> describe_ms, query_ms, verify_ms, pose_graph_ms;
};

// What a map file holds: keyframes (corrected pose in T_W_B_odom's place is not enough, so both),
// and the pose-graph edges between them.
struct MapData {
  std::vector<LoopKeyframe> keyframes;  // ids 0..n-1
  std::vector<SE3> poses;               // map-frame (corrected) pose of each keyframe
  std::vector<PoseGraphEdge> edges;
  int descriptor_bits = 0;
};

class LoopCloser {
 public:
  // deterministic: processing happens inside AddKeyframe (no thread).
  LoopCloser(const LoopOptions& options, const CameraCalibration& cam0, const frontend::FrontendOptions& frontend,
             std::shared_ptr<const Vocabulary> vocabulary, bool deterministic);
  ~LoopCloser();
  LoopCloser(const LoopCloser&) = delete;
  LoopCloser& operator=(const LoopCloser&) = delete;

  // Loads a map before the first keyframe: it becomes the fixed segment -1 (the map frame).
  void LoadMap(const MapData& map);
  // Queues (or processes) one keyframe; `image` is its raw 8-bit left image; `now` the time of
  // the newest frame of the run (keyframes arrive after leaving the window), for first_map_link.
  // features: the front-end's extraction of that image (Tracker::LastLeftFeatures), reused
  // when loop.reuse_frontend_features is on; may be null.
  void AddKeyframe(const KeyframeData& kd, const cv::Mat& image, Timestamp now = 0,
                   std::shared_ptr<const frontend::ExtractedFeatures> features = nullptr);
  // Processes everything queued and stops the thread. Idempotent.
  void Finish();
  // For a run that is interrupted: drops the queued keyframes (the one being processed is
  // finished) and stops the thread; returns how many were dropped. Idempotent.
  int AbandonQueued();

  // Map-frame pose of an odometry pose at time t of the current run (after Finish, or any time:
  // uses the graph as optimized so far). nullopt while t's segment is not linked to the map.
  std::optional<SE3> Correct(Timestamp t, const SE3& T_W_B_odom) const;
  // The corrected trajectory of `odometry` (poses of unlinked segments are left out).
  Trajectory CorrectTrajectory(const Trajectory& odometry) const;
  // Corrected keyframe poses of this run.
  Trajectory CorrectedKeyframes() const;
  MapData ExportMap() const;
  LoopStats stats() const;
  // For live viewers: the accepted loops and the corrected keyframes so far, without waiting.
  // false (outputs untouched) while the loop thread holds the graph, e.g. optimizing it.
  bool TryPeek(std::vector<LoopMatch>* loops, Trajectory* corrected_keyframes) const;
  // Data time (newest frame of the run) when this run was first linked to a loaded map.
  std::optional<Timestamp> first_map_link() const;

 private:
  struct Segment {
    bool linked = false;
    int first_node = -1;
  };
  void Process(const KeyframeData& kd, const cv::Mat& image, Timestamp now, const frontend::ExtractedFeatures* features);
  // The keyframe as a pose-graph node only: time, segment, odometry pose, no descriptors.
  LoopKeyframe BareKeyframe(const KeyframeData& kd) const;
  // BareKeyframe with its descriptors, bag of words and 3D points (from kd's tracked features).
  LoopKeyframe DescribeKeyframe(const KeyframeData& kd, const cv::Mat& image,
                                const frontend::ExtractedFeatures* features, bool* from_frontend) const;
  // loop.describe_interval_s: whether kd is described (and then remembers it as the last one).
  bool ShouldDescribe(const KeyframeData& kd);
  void LinkSegment(int segment, int query_node, const SE3& desired_pose);
  Trajectory CorrectedKeyframesLocked() const;  // mutex_ held
  int SegmentIndex(int segment) const { return segment + 1; }  // -1 (map) -> 0

  LoopOptions options_;
  CameraCalibration cam_;
  std::shared_ptr<const Vocabulary> voc_;
  KeyframeDescriber describer_;
  LoopDetector detector_;
  BowDatabase db_;
  PoseGraph graph_;
  std::vector<LoopKeyframe> keyframes_;
  std::vector<Segment> segments_;
  std::vector<int> run_nodes_;  // nodes of this run, by time
  int last_segment_ = -2;
  Timestamp last_described_t_ = 0;  // of the current segment (valid once it has described one)
  bool segment_described_ = false;
  int loops_since_opt_ = 0;
  std::optional<Timestamp> first_map_link_;
  LoopStats stats_;
  mutable std::mutex mutex_;  // guards the graph/stats against readers while the thread works

  bool deterministic_;
  struct Job {
    KeyframeData kd;
    cv::Mat image;
    Timestamp now = 0;
    std::shared_ptr<const frontend::ExtractedFeatures> features;
  };
  std::unique_ptr<BoundedQueue<Job>> queue_;
  std::thread worker_;
  bool finished_ = false;
};

// Loads the vocabulary for `options` (FindVocabulary); nullptr when loop closure is disabled, or
// with one warning when no vocabulary is found. A configured vocabulary that is missing falls
// back (one warning) to the default one with loop.descriptor "orb" (written into *options).
std::shared_ptr<const Vocabulary> LoadLoopVocabulary(LoopOptions* options);

}  // namespace dkvins::loop
