// dkvins run with `map.enabled: true`: the live Gaussian-splat map's side of RunObserver. It
// hands every keyframe that appears in the window (time and body pose, as the window holds it
// then) to a map::LiveMapper, which loads the keyframe's stereo pair from the dataset folder on
// its own thread and trains while tracking runs; after the run, Finish moves the map to the
// loop-corrected poses and writes OUT/map.ply and OUT/map_live.json. It copies two values per
// keyframe on the runner's thread and never waits (run_observer.h). FanoutObserver lets the
// browser viewer and the map watch one run.
#pragma once
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "io/euroc_dataset.h"
#include "map/live_mapper.h"
#include "pipeline/run_observer.h"

namespace dkvins::pipeline {

class LiveMapObserver : public RunObserver {
 public:
  // dataset: the run's image folder (EuRoC, TUM-VI or UZH-FPV layout, stereo); throws
  // ConfigError / DataError naming what is missing.
  LiveMapObserver(const map::LiveMapOptions& options, const std::string& dataset);
  void OnWindow(const ObservedWindow& window) override;
  void OnFinished(const Trajectory& trajectory_loop) override { trajectory_loop_ = trajectory_loop; }
  // After the run: finishes the map, writes out_dir/map.ply and out_dir/map_live.json.
  void Finish(const std::string& out_dir);

 private:
  io::EurocDataset dataset_;
  std::unique_ptr<map::LiveMapper> mapper_;
  Timestamp newest_ = 0;  // newest keyframe handed on
  Trajectory trajectory_loop_;
};

class FanoutObserver : public RunObserver {
 public:
  explicit FanoutObserver(std::vector<RunObserver*> observers);  // nullptr entries are skipped
  bool empty() const { return observers_.empty(); }
  void OnFrame(const ObservedFrame& f) override;
  void OnWindow(const ObservedWindow& w) override;
  void OnStats(const ObservedStats& s) override;
  void OnFinished(const Trajectory& t) override;

 private:
  std::vector<RunObserver*> observers_;
};

}  // namespace dkvins::pipeline
