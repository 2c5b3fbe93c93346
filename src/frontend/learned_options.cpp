#include "frontend/learned_options.h"

#include <cmath>

#include <fmt/format.h>

namespace dkvins {

std::string LearnedOptions::Check() const {
  if (device != "cpu" && device != "cuda") return fmt::format("learned.device must be cpu or cuda, got '{}'", device);
  if (max_keypoints < 1) return fmt::format("learned.max_keypoints must be >= 1, got {}", max_keypoints);
  if (!std::isfinite(score_threshold)) return "learned.score_threshold must be finite";
  if (matcher != "nn" && matcher != "lightglue")
    return fmt::format("learned.matcher must be nn or lightglue, got '{}'", matcher);
  if (!(nn_max_distance > 0.0 && std::isfinite(nn_max_distance)))
    return fmt::format("learned.nn_max_distance must be > 0, got {}", nn_max_distance);
  if (!(nn_ratio > 0.0 && nn_ratio <= 1.0)) return fmt::format("learned.nn_ratio must be in (0, 1], got {}", nn_ratio);
  return "";
}

void LearnedOptions::Load(const ConfigNode& n) {
  n.Get("variant", &variant);
  n.Get("model_dir", &model_dir);
  n.Get("device", &device);
  n.Get("max_keypoints", &max_keypoints);
  n.Get("score_threshold", &score_threshold);
  n.Get("matcher", &matcher);
  n.Get("nn_max_distance", &nn_max_distance);
  n.Get("nn_ratio", &nn_ratio);
  n.CheckNoUnknownKeys();
}

void LearnedOptions::Save(YAML::Node& n) const {
  n["variant"] = variant;
  n["model_dir"] = model_dir;
  n["device"] = device;
  n["max_keypoints"] = max_keypoints;
  n["score_threshold"] = score_threshold;
  n["matcher"] = matcher;
  n["nn_max_distance"] = nn_max_distance;
  n["nn_ratio"] = nn_ratio;
}

bool LearnedOptions::operator==(const LearnedOptions& o) const {
  return variant == o.variant && model_dir == o.model_dir && device == o.device &&
         max_keypoints == o.max_keypoints && score_threshold == o.score_threshold && matcher == o.matcher &&
         nn_max_distance == o.nn_max_distance && nn_ratio == o.nn_ratio;
}

}  // namespace dkvins
