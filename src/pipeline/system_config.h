// The whole configuration of a run: estimator + front-end, loaded from one YAML file.
// Calibration is not in it: it comes from the dataset (sensor.yaml files).
#pragma once
#include <string>

#include <yaml-cpp/yaml.h>

#include "backend/estimator_options.h"
#include "core/config.h"
#include "filter/msckf_options.h"
#include "frontend/frontend_options.h"
#include "loop/loop_options.h"

namespace dkvins::pipeline {

struct SystemConfig {
  backend::EstimatorOptions estimator;
  filter::MsckfOptions msckf;  // `msckf:` block, used when estimator.type is msckf
  FrontendOptions frontend;
  loop::LoopOptions loop;   // `loop:` block; off unless enabled
  int queue_capacity = 4;   // frames between the front-end and back-end threads

  std::string Check() const;
  void Load(const ConfigNode& n);
  void Save(YAML::Node& n) const;
  static SystemConfig LoadFile(const std::string& path);  // throws ConfigError
};

}  // namespace dkvins::pipeline
