// Options of loop closure (`loop:` block of the system config).
#pragma once
#include <string>

#include <yaml-cpp/yaml.h>

#include "core/config.h"
#include "loop/keyframe_describer.h"
#include "loop/loop_detector.h"
#include "loop/pose_graph.h"

namespace dkvins::loop {

struct LoopOptions {
  bool enabled = false;
  // "" = default search: <exe dir>/vocab/orb_default.bin, then <build dir>/vocab/orb_default.bin
  // ($DKVINS_BINARY_DIR); otherwise a file path. Missing when enabled: a warning, loop disabled.
  std::string vocabulary;
  double exclude_recent_s = 5.0;    // keyframes newer than this (and the last exclude_recent) are never candidates
  LoopDetectorOptions detector;
  PoseGraphMode mode = PoseGraphMode::k4Dof;  // "4dof" | "6dof"
  KeyframeDescriberOptions describer;
  bool threaded = true;             // own thread (ignored in deterministic runs)
  int optimize_every = 1;           // pose-graph optimization after every N-th verified loop

  std::string Check() const;
  void Load(const ConfigNode& n);
  void Save(YAML::Node& n) const;
};

std::string ToString(PoseGraphMode m);
PoseGraphMode ParsePoseGraphMode(const std::string& s);  // ConfigError

// The vocabulary file to use: `configured` when set, else the default search; "" if none found.
std::string FindVocabulary(const std::string& configured);

}  // namespace dkvins::loop
