// Options of the OpenCV descriptor front-ends (ORB, SIFT, AKAZE) and their brute-force matcher.
#pragma once
#include <string>

#include <yaml-cpp/yaml.h>

#include "core/config.h"

namespace dkvins {

struct DescriptorOptions {
  // ORB (defaults of the agile-flight study: 1500 features, 1.2, 8 levels, FAST 20, patch 31).
  int orb_features = 1500;
  double orb_scale_factor = 1.2;
  int orb_levels = 8;
  int orb_fast_threshold = 20;
  int orb_patch_size = 31;
  int orb_wta_k = 2;
  // Matching.
  double ratio = 0.7;       // Lowe ratio test
  bool cross_check = false;

  std::string Check() const;  // "" when valid
  void Load(const ConfigNode& n);
  void Save(YAML::Node& n) const;
  bool operator==(const DescriptorOptions& o) const;
};

}  // namespace dkvins
