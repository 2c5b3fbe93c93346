#include "frontend/descriptor_options.h"

#include <cmath>

#include <fmt/format.h>

namespace dkvins {

std::string DescriptorOptions::Check() const {
  if (orb_features < 1) return fmt::format("descriptor.orb_features must be >= 1, got {}", orb_features);
  if (!(orb_scale_factor > 1.0 && std::isfinite(orb_scale_factor)))
    return fmt::format("descriptor.orb_scale_factor must be > 1, got {}", orb_scale_factor);
  if (orb_levels < 1) return fmt::format("descriptor.orb_levels must be >= 1, got {}", orb_levels);
  if (orb_fast_threshold < 1) return fmt::format("descriptor.orb_fast_threshold must be >= 1, got {}", orb_fast_threshold);
  if (orb_patch_size < 3) return fmt::format("descriptor.orb_patch_size must be >= 3, got {}", orb_patch_size);
  if (orb_wta_k < 2 || orb_wta_k > 4) return fmt::format("descriptor.orb_wta_k must be 2, 3 or 4, got {}", orb_wta_k);
  if (!(ratio > 0.0 && ratio <= 1.0)) return fmt::format("descriptor.ratio must be in (0, 1], got {}", ratio);
  return "";
}

void DescriptorOptions::Load(const ConfigNode& n) {
  n.Get("orb_features", &orb_features);
  n.Get("orb_scale_factor", &orb_scale_factor);
  n.Get("orb_levels", &orb_levels);
  n.Get("orb_fast_threshold", &orb_fast_threshold);
  n.Get("orb_patch_size", &orb_patch_size);
  n.Get("orb_wta_k", &orb_wta_k);
  n.Get("ratio", &ratio);
  n.Get("cross_check", &cross_check);
  n.CheckNoUnknownKeys();
}

void DescriptorOptions::Save(YAML::Node& n) const {
  n["orb_features"] = orb_features;
  n["orb_scale_factor"] = orb_scale_factor;
  n["orb_levels"] = orb_levels;
  n["orb_fast_threshold"] = orb_fast_threshold;
  n["orb_patch_size"] = orb_patch_size;
  n["orb_wta_k"] = orb_wta_k;
  n["ratio"] = ratio;
  n["cross_check"] = cross_check;
}

bool DescriptorOptions::operator==(const DescriptorOptions& o) const {
  return orb_features == o.orb_features && orb_scale_factor == o.orb_scale_factor && orb_levels == o.orb_levels &&
         orb_fast_threshold == o.orb_fast_threshold && orb_patch_size == o.orb_patch_size &&
         orb_wta_k == o.orb_wta_k && ratio == o.ratio && cross_check == o.cross_check;
}

}  // namespace dkvins
