// Watching a run while it goes (the browser viewer, src/viewer): plain values the runner hands to
// an observer. RunOptions::observer is a pointer; nullptr (the default) costs nothing.
// Threading: every call comes from the runner's estimator thread, in frame order, and must return
// at once (copy what is needed, never wait on I/O or on a client). Frame-rate calls (OnFrame)
// carry what changes every frame; the rest come at most about twice a second (ObserverFeed).
#pragma once
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/feature_frame.h"
#include "core/lie.h"
#include "core/time.h"
#include "core/trajectory.h"

namespace dkvins::pipeline {

struct ObservedFeature {
  FeatureId id = 0;
  float u = 0, v = 0;    // raw left pixel
  int track_length = 1;  // frames this id has been seen in, this one included
  bool stereo = false;   // matched in the right image
};

struct ObservedFrame {
  Timestamp t = 0;
  int index = 0;                 // frames estimated so far, this one included (1-based)
  std::optional<SE3> T_W_B;      // nullopt before initialization (then no trajectory point)
  cv::Mat left;                  // the raw left image, shared (not copied): read-only; may be empty
  std::vector<ObservedFeature> features;
};

struct ObservedLoop {
  Timestamp t_query = 0, t_candidate = 0;
  int inliers = 0;
};

// Throttled (~2 Hz) view of the slower-changing state.
struct ObservedWindow {
  std::vector<Vec3> landmarks;    // world points of the window's features (needs keyframe data: loop closure on)
  Trajectory keyframes;           // window keyframes, newest last
  Trajectory corrected_keyframes; // loop-corrected keyframe poses so far (empty without loop closure)
  std::vector<ObservedLoop> loops;  // every accepted loop so far
};

struct ObservedStats {
  int frames = 0, keyframes = 0, resets = 0, loops = 0;
  double fps = 0;                       // frames per wall-clock second over the last interval
  std::map<std::string, double> stage_ms;  // newest per-stage times (tracking, estimator, ...)
};

class RunObserver {
 public:
  virtual ~RunObserver() = default;
  virtual void OnFrame(const ObservedFrame& frame) {}
  virtual void OnWindow(const ObservedWindow& window) {}
  virtual void OnStats(const ObservedStats& stats) {}
  // The run's end: the loop-corrected trajectory of every frame (empty without loop closure).
  virtual void OnFinished(const Trajectory& trajectory_loop) {}
};

}  // namespace dkvins::pipeline
