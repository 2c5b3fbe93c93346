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
  // "" = the default ORB vocabulary: <exe dir>/vocab/orb_default.bin (built by the build), then
  // $DKVINS_BINARY_DIR/vocab/orb_default.bin. Otherwise an absolute path, or a relative one looked
  // up next to the config file, then next to the executable (never the working directory).
  // Missing when enabled: one warning, and loop closure falls back to the default vocabulary
  // with ORB keyframe descriptors (or is off when that is missing too).
  std::string vocabulary;
  std::string config_dir;           // folder of the config file that set `vocabulary` (not saved)
  // "frontend": keyframes are described like the front-end (its extractor); "orb": ORB at the
  // tracked corners as for KLT, whatever the front-end (fits the default ORB vocabulary).
  std::string descriptor = "frontend";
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

// The vocabulary file to use: `configured` when set (absolute, or relative to config_dir, then to
// the executable's folder), else the default search; "" if none found.
std::string FindVocabulary(const std::string& configured, const std::string& config_dir = "");
// Where the search for `configured` looked, for messages ("a, b").
std::string VocabularySearchPlaces(const std::string& configured, const std::string& config_dir = "");

}  // namespace dkvins::loop
