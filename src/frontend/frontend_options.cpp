#include "frontend/frontend_options.h"

#include <cmath>

#include <fmt/format.h>

namespace dkvins::frontend {

std::string FrontendOptions::Check() const {
  if (tracker != "klt" && tracker != "orb" && tracker != "sift" && tracker != "akaze" && tracker != "xfeat" &&
      tracker != "aliked" && tracker != "disk")
    return fmt::format("tracker: unknown tracker '{}' (known: klt, orb, sift, akaze, xfeat, aliked, disk)", tracker);
  if (max_features < 1) return fmt::format("max_features must be >= 1, got {}", max_features);
  if (detect_min_missing < 1) return fmt::format("detect_min_missing must be >= 1, got {}", detect_min_missing);
  if (!(std::isfinite(min_distance) && min_distance >= 0.0))
    return fmt::format("min_distance must be a finite number >= 0, got {}", min_distance);
  if (!(quality_level > 0.0 && quality_level < 1.0))
    return fmt::format("quality_level must be in (0, 1), got {}", quality_level);
  if (border_px < 0) return fmt::format("border_px must be >= 0, got {}", border_px);
  if (klt_window < 3 || klt_window % 2 == 0)
    return fmt::format("klt_window must be an odd number >= 3, got {}", klt_window);
  if (pyramid_levels < 0 || pyramid_levels > 8)
    return fmt::format("pyramid_levels must be in [0, 8], got {}", pyramid_levels);
  if (stereo_seeded_levels < -1 || stereo_seeded_levels > pyramid_levels)
    return fmt::format("stereo_seeded_levels must be -1 (off) or in [0, pyramid_levels = {}], got {}", pyramid_levels,
                       stereo_seeded_levels);
  if (klt_max_iterations < 1) return fmt::format("klt_max_iterations must be >= 1, got {}", klt_max_iterations);
  if (!(klt_epsilon > 0.0 && std::isfinite(klt_epsilon)))
    return fmt::format("klt_epsilon must be a finite number > 0, got {}", klt_epsilon);
  if (!(fb_threshold_px > 0.0 && std::isfinite(fb_threshold_px)))
    return fmt::format("fb_threshold_px must be a finite number > 0, got {}", fb_threshold_px);
  if (lk_implementation != "opencv" && lk_implementation != "own")
    return fmt::format("lk_implementation must be opencv or own, got '{}'", lk_implementation);
  if (!(ransac_threshold_px > 0.0 && std::isfinite(ransac_threshold_px)))
    return fmt::format("ransac_threshold_px must be a finite number > 0, got {}", ransac_threshold_px);
  if (!(ransac_focal_px > 0.0 && std::isfinite(ransac_focal_px)))
    return fmt::format("ransac_focal_px must be a finite number > 0, got {}", ransac_focal_px);
  if (!(max_ray_angle_deg > 0.0 && max_ray_angle_deg <= 90.0))
    return fmt::format("max_ray_angle_deg must be in (0, 90], got {}", max_ray_angle_deg);
  if (!(epipolar_threshold_px > 0.0 && std::isfinite(epipolar_threshold_px)))
    return fmt::format("epipolar_threshold_px must be a finite number > 0, got {}", epipolar_threshold_px);
  if (!(clahe_clip_limit > 0.0 && std::isfinite(clahe_clip_limit)))
    return fmt::format("clahe_clip_limit must be a finite number > 0, got {}", clahe_clip_limit);
  if (clahe_tiles < 1) return fmt::format("clahe_tiles must be >= 1, got {}", clahe_tiles);
  if (equalization != "none" && equalization != "clahe" && equalization != "global")
    return fmt::format("equalization must be none, clahe or global, got '{}'", equalization);
  if (!(std::isfinite(blur_sigma) && blur_sigma >= 0.0 && blur_sigma <= 20.0))
    return fmt::format("blur_sigma must be in [0, 20] px, got {}", blur_sigma);
  if (match_candidates < 1) return fmt::format("match_candidates must be >= 1, got {}", match_candidates);
  if (!(std::isfinite(match_radius_px) && match_radius_px >= 0.0))
    return fmt::format("match_radius_px must be a finite number >= 0, got {}", match_radius_px);
  if (!(std::isfinite(stereo_band_px) && stereo_band_px > 0.0))
    return fmt::format("stereo_band_px must be a finite number > 0, got {}", stereo_band_px);
  if (refine_window < 3 || refine_window > 61 || refine_window % 2 == 0)
    return fmt::format("refine_window must be odd, in [3, 61], got {}", refine_window);
  if (!(std::isfinite(refine_max_px) && refine_max_px > 0.0 && refine_max_px <= 20.0))
    return fmt::format("refine_max_px must be in (0, 20], got {}", refine_max_px);
  if (describe_interval < 1 || describe_interval > 100)
    return fmt::format("describe_interval must be in [1, 100] frames, got {}", describe_interval);
  if (!(describe_below_tracked >= 0.0 && describe_below_tracked <= 1.0))
    return fmt::format("describe_below_tracked must be in [0, 1], got {}", describe_below_tracked);
  if (follow_equalization != "same" && follow_equalization != "none" && follow_equalization != "clahe" &&
      follow_equalization != "global")
    return fmt::format("follow_equalization must be same, none, clahe or global, got '{}'", follow_equalization);
  if (std::string e = descriptor.Check(); !e.empty()) return e;
  if (std::string e = learned.Check(); !e.empty()) return e;
  return "";
}

void FrontendOptions::Load(const ConfigNode& n) {
  LoadFields(n, this);
  const std::string err = Check();
  if (!err.empty()) {
    std::string where = n.KeyPath("x");  // "prefix.x" or "x"
    where.pop_back();
    throw ConfigError(fmt::format("{}: frontend options{}: {}", n.file(),
                                  where.empty() ? "" : " '" + where.substr(0, where.size() - 1) + "'", err));
  }
}

void FrontendOptions::Save(YAML::Node& n) const { SaveFields(*this, n); }

bool FrontendOptions::operator==(const FrontendOptions& o) const { return FieldsEqual(*this, o); }

}  // namespace dkvins::frontend
