// Options of the learned front-ends (XFeat, ALIKED, DISK) and their matchers (NN, LightGlue).
#pragma once
#include <string>

#include <yaml-cpp/yaml.h>

#include "core/config.h"

namespace dkvins {

struct LearnedOptions {
  std::string variant = "";     // model variant, e.g. "t16" / "n16" / "n32" for ALIKED; "" = default
  std::string model_dir = "";   // where exported TorchScript models live; "" = search (see learned/)
  std::string device = "cpu";   // "cpu" or "cuda"
  int max_keypoints = 512;      // detection budget per image
  double score_threshold = 0.0; // keypoints with a lower score are dropped
  std::string matcher = "nn";   // "nn" (mutual nearest neighbour) or "lightglue"
  double nn_max_distance = 1.0; // L2 bound on normalized descriptors for NN matches
  double nn_ratio = 1.0;        // ratio test (1 = off)

  std::string Check() const;  // "" when valid
  void Load(const ConfigNode& n);
  void Save(YAML::Node& n) const;
  bool operator==(const LearnedOptions& o) const;
};

}  // namespace dkvins
