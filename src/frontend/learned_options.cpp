#include "frontend/learned_options.h"

#include <cmath>

#include <fmt/format.h>

#include "core/error.h"

namespace dkvins::frontend {

std::string LearnedOptions::Check() const {
  if (device != "cpu" && device != "cuda") return fmt::format("learned.device must be cpu or cuda, got '{}'", device);
  if (threads < 0) return fmt::format("learned.threads must be >= 0, got {}", threads);
  if (max_keypoints < 1) return fmt::format("learned.max_keypoints must be >= 1, got {}", max_keypoints);
  if (!std::isfinite(score_threshold)) return "learned.score_threshold must be finite";
  if (candidate_factor < 1 || candidate_factor > 64)
    return fmt::format("learned.candidate_factor must be in [1, 64], got {}", candidate_factor);
  if (!(min_score_ratio >= 0.0 && min_score_ratio <= 1.0))
    return fmt::format("learned.min_score_ratio must be in [0, 1], got {}", min_score_ratio);
  if (subpixel_radius < 0 || subpixel_radius > 8)
    return fmt::format("learned.subpixel_radius must be in [0, 8], got {}", subpixel_radius);
  if (!(input_scale > 0.0 && input_scale <= 1.0))
    return fmt::format("learned.input_scale must be in (0, 1], got {}", input_scale);
  if (mmap_threshold_kb < 0 || mmap_threshold_kb > (1 << 20))
    return fmt::format("learned.mmap_threshold_kb must be in [0, 1048576], got {}", mmap_threshold_kb);
  if (grid_cell_px < 8) return fmt::format("learned.grid_cell_px must be >= 8, got {}", grid_cell_px);
  if (matcher != "nn" && matcher != "lightglue")
    return fmt::format("learned.matcher must be nn or lightglue, got '{}'", matcher);
  if (!(nn_max_distance > 0.0 && std::isfinite(nn_max_distance)))
    return fmt::format("learned.nn_max_distance must be > 0, got {}", nn_max_distance);
  if (!(nn_ratio > 0.0 && nn_ratio <= 1.0)) return fmt::format("learned.nn_ratio must be in (0, 1], got {}", nn_ratio);
  if (!(depth_confidence <= 1.0 && std::isfinite(depth_confidence)))
    return fmt::format("learned.depth_confidence must be <= 1 (negative disables), got {}", depth_confidence);
  if (!(width_confidence <= 1.0 && std::isfinite(width_confidence)))
    return fmt::format("learned.width_confidence must be <= 1 (negative disables), got {}", width_confidence);
  if (!(filter_threshold >= 0.0 && filter_threshold < 1.0))
    return fmt::format("learned.filter_threshold must be in [0, 1), got {}", filter_threshold);
  if (stereo_matching != "descriptor" && stereo_matching != "lk" && stereo_matching != "seeded")
    return fmt::format("learned.stereo_matching must be descriptor, lk or seeded, got '{}'", stereo_matching);
  return "";
}

void LearnedOptions::Load(const ConfigNode& n) { LoadFields(n, this); }

void LearnedOptions::Save(YAML::Node& n) const { SaveFields(*this, n); }

bool LearnedOptions::operator==(const LearnedOptions& o) const { return FieldsEqual(*this, o); }

std::string ResolvedVariant(const std::string& tracker, const std::string& variant) {
  if (tracker == "aliked") {
    const std::string v = variant.empty() ? "n16" : variant;
    if (v != "t16" && v != "n16" && v != "n32")
      throw ConfigError(fmt::format("frontend.learned.variant: ALIKED has t16, n16, n32, got '{}'", variant));
    return v;
  }
  if (tracker == "xfeat" || tracker == "disk") {
    if (!variant.empty())
      throw ConfigError(fmt::format("frontend.learned.variant: {} has no variants, got '{}'", tracker, variant));
    return "";
  }
  throw ConfigError(fmt::format("frontend.tracker '{}' is not a learned tracker (xfeat, aliked, disk)", tracker));
}

std::string ExtractorModelFile(const std::string& tracker, const std::string& variant) {
  const std::string v = ResolvedVariant(tracker, variant);
  return v.empty() ? tracker + ".pt" : tracker + "-" + v + ".pt";
}

std::string LightGlueModelFile(const std::string& tracker) {
  ResolvedVariant(tracker, tracker == "aliked" ? "n16" : "");  // validates the tracker name
  // LighterGlue (the XFeat authors' small LightGlue) for XFeat; the official cvg layouts otherwise.
  return tracker == "xfeat" ? "lighterglue-xfeat.pt" : "lightglue-" + tracker + ".pt";
}

}  // namespace dkvins::frontend
