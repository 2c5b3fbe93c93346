// The whole configuration of a run: estimator + front-end, loaded from one YAML file.
// Calibration is not in it: it comes from the dataset (sensor.yaml files).
#pragma once
#include <string>

#include <yaml-cpp/yaml.h>

#include "backend/estimator_options.h"
#include "core/config.h"
#include "core/option_fields.h"
#include "filter/msckf_options.h"
#include "frontend/frontend_options.h"
#include "loop/loop_options.h"
#include "map/live_map_options.h"
#include "pipeline/output_options.h"

namespace dkvins::pipeline {

struct SystemConfig {
  backend::EstimatorOptions estimator;
  filter::MsckfOptions msckf;  // `msckf:` block, used when estimator.type is msckf
  frontend::FrontendOptions frontend;
  loop::LoopOptions loop;   // `loop:` block; off unless enabled
  map::LiveMapOptions map;  // `map:` block: Gaussian-splat map on a background thread; off unless enabled
  OutputOptions output;     // `output:` block: optional files (state.csv, landmarks.ply)
  int queue_capacity = 4;   // frames between the front-end and back-end threads
  // Set by Load: the file did not give estimator.focal_px / frontend.ransac_focal_px, so a run
  // takes them from the rig's calibration (pipeline/calibration_scales.h) instead of the
  // options' defaults (EuRoC's 460 px). Not written by Save: Save writes the values.
  bool focal_px_from_calibration = false;
  bool ransac_focal_px_from_calibration = false;

  // The one list of the YAML keys (core/option_fields.h); the *_from_calibration flags say
  // where a value came from and are not options.
  template <class Self, class V>
  static void VisitFields(Self& o, V& v) {
    v.Block("estimator", &o.estimator);
    v.Block("msckf", &o.msckf);
    v.Block("frontend", &o.frontend);
    v.Block("loop", &o.loop);
    v.Block("map", &o.map);
    v.Block("output", &o.output);
    v("queue_capacity", &o.queue_capacity);
  }

  std::string Check() const;
  void Load(const ConfigNode& n);
  void Save(YAML::Node& n) const;
  bool operator==(const SystemConfig& o) const;  // every listed field, nested blocks included
  static SystemConfig LoadFile(const std::string& path);  // throws ConfigError
};

}  // namespace dkvins::pipeline
