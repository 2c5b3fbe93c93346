// Optional outputs of a run (`output:` block of a config; `dkvins run --state-csv --landmarks-ply`).
//   state_csv:     OUT/state.csv, the full state of every frame with its standard deviations
//                  (io/trajectory_io.h: state csv). The sliding window then computes the newest
//                  frame's marginal covariance after each solve (backend/state_covariance.h).
//   landmarks_ply: OUT/landmarks.ply, the landmarks of the final map (pipeline/landmark_map.h).
#pragma once
#include <yaml-cpp/yaml.h>

#include "core/config.h"
#include "core/option_fields.h"

namespace dkvins::pipeline {

struct OutputOptions {
  bool state_csv = false;
  bool landmarks_ply = false;

  template <class Self, class V>
  static void VisitFields(Self& o, V& v) {
    v("state_csv", &o.state_csv);
    v("landmarks_ply", &o.landmarks_ply);
  }
  void Load(const ConfigNode& n) { LoadFields(n, this); }
  void Save(YAML::Node& n) const { SaveFields(*this, n); }
  bool operator==(const OutputOptions& o) const { return FieldsEqual(*this, o); }
};

}  // namespace dkvins::pipeline
