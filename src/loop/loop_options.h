// Options of loop closure (`loop:` block of the system config).
#pragma once
#include <string>

#include <yaml-cpp/yaml.h>

#include "core/config.h"
#include "core/option_fields.h"
#include "loop/keyframe_describer.h"
#include "loop/loop_detector.h"
#include "loop/pose_graph.h"

namespace dkvins::loop {

std::string ToString(PoseGraphMode m);
PoseGraphMode ParsePoseGraphMode(const std::string& s);  // ConfigError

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
  // A keyframe is described, queried and added to the database only when it is at least this
  // long after the last described keyframe of its segment (the first of a segment always is);
  // the others are pose-graph nodes only. 0: every keyframe. 0.2 s: the 40 s rendered `loop`
  // sequence (stereo_imu, deterministic) keeps its loop-corrected ATE (2.3 mm) describing 192 of
  // 669 keyframes instead of all (0.3 s: 2.7 mm); describing is most of the loop thread's time.
  double describe_interval_s = 0.2;
  LoopDetectorOptions detector;
  PoseGraphMode mode = PoseGraphMode::k4Dof;  // "4dof" | "6dof"
  KeyframeDescriberOptions describer;
  bool threaded = true;             // own thread (ignored in deterministic runs)
  int optimize_every = 1;           // pose-graph optimization after every N-th verified loop

  // The one list of the YAML keys (core/option_fields.h). The detector's and the describer's
  // options sit flat in the `loop:` block; config_dir is where the file was, not an option.
  template <class Self, class V>
  static void VisitFields(Self& o, V& v) {
    v("enabled", &o.enabled);
    v("vocabulary", &o.vocabulary);
    v("descriptor", &o.descriptor);
    v("exclude_recent_s", &o.exclude_recent_s);
    v("describe_interval_s", &o.describe_interval_s);
    v("exclude_recent", &o.detector.exclude_recent);
    v("min_score", &o.detector.min_score);
    v("min_relative_score", &o.detector.min_relative_score);
    v("island", &o.detector.island);
    v("max_verify", &o.detector.max_verify);
    v("fv_levels_up", &o.detector.fv_levels_up);
    v("min_matches", &o.detector.min_matches);
    v("min_inliers", &o.detector.min_inliers);
    v("ransac_px", &o.detector.ransac_px);
    v("ratio", &o.detector.ratio);
    v.Enum("fundamental", &o.detector.fundamental, ParseFundamentalCheck, ToString);
    v("fundamental_px", &o.detector.fundamental_px);
    v("max_hamming", &o.detector.max_hamming);
    v("max_translation_m", &o.detector.max_translation_m);
    v("extra_fast_corners", &o.describer.extra_fast_corners);
    v("fast_threshold", &o.describer.fast_threshold);
    v("max_extracted_features", &o.describer.max_extracted_features);
    v("associate_radius_px", &o.describer.associate_radius_px);
    v("reuse_frontend_features", &o.describer.reuse_frontend_features);
    v.Enum("mode", &o.mode, ParsePoseGraphMode, ToString);
    v("threaded", &o.threaded);
    v("optimize_every", &o.optimize_every);
  }

  std::string Check() const;
  void Load(const ConfigNode& n);
  void Save(YAML::Node& n) const;
  bool operator==(const LoopOptions& o) const;  // the listed fields (not config_dir)
};

// The vocabulary file to use: `configured` when set (absolute, or relative to config_dir, then to
// the executable's folder), else the default search; "" if none found.
std::string FindVocabulary(const std::string& configured, const std::string& config_dir = "");
// Where the search for `configured` looked, for messages ("a, b").
std::string VocabularySearchPlaces(const std::string& configured, const std::string& config_dir = "");

}  // namespace dkvins::loop
